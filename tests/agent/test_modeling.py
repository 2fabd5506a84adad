"""Shapes, the observation contract, attention maps and the geometry path of TriRelVLA."""

import numpy as np
import pytest
import torch

from tests.agent.fixtures import observation
from trirelvla_agent.policies.trirelvla.embedding import patch_centres_world
from trirelvla_agent.policies.trirelvla.losses import OBJECT_LABELS, masks_to_grid


def test_forward_and_chunk_shapes(make_policy, batch):
    policy = make_policy()
    loss, logs = policy(batch)
    assert loss.ndim == 0 and torch.isfinite(loss)
    assert {"loss", "loss_act", "loss_object", "loss_hand"} <= set(logs)
    chunk = policy.predict_action_chunk(batch)
    assert chunk.shape == (4, policy.config.chunk_size, 7)
    assert chunk.abs().max() <= 1.0


def test_select_action_uses_a_queue_over_the_chunk(make_policy, monkeypatch):
    policy = make_policy(n_action_steps=4).eval()
    obs = observation()
    calls = []
    real = policy.predict_action_chunk
    monkeypatch.setattr(policy, "predict_action_chunk", lambda *a, **k: calls.append(1) or real(*a, **k))
    actions = [policy.select_action(obs) for _ in range(9)]
    assert len(calls) == 3  # steps 0, 4, 8
    assert all(a.shape == (7,) and a.dtype == np.float32 for a in actions)
    chunk = real(obs, batched=False)[0].numpy()
    np.testing.assert_allclose(np.stack(actions[:4]), chunk[:4], atol=1e-6)
    policy.reset()
    policy.select_action(obs)
    assert len(calls) == 4


def test_observation_without_masks_is_accepted(make_policy):
    obs = observation(with_masks=False)
    assert not any(k.endswith("_mask") for k in obs)
    assert make_policy().eval().select_action(obs).shape == (7,)


def test_missing_keys_are_named(make_policy):
    obs = observation()
    del obs["wrist_depth"], obs["agentview_intrinsics"]
    with pytest.raises(ValueError, match=r"wrist_depth.*|agentview_intrinsics") as err:
        make_policy().select_action(obs)
    assert "wrist_depth" in str(err.value) and "agentview_intrinsics" in str(err.value)


def test_wrong_image_size_is_named(make_policy):
    obs = observation(size=96)
    with pytest.raises(ValueError, match="agentview_rgb.*96"):
        make_policy().select_action(obs)


def test_attention_maps_are_distributions_on_the_mask_grid(make_policy, batch):
    policy = make_policy()
    maps = policy.attention_maps(batch)
    assert set(maps) == {"A_object", "A_hand", "A_object_node", "A_hand_node"}
    g, V = policy.config.grid_size, len(policy.config.cameras)
    target = masks_to_grid(policy.prepare(batch)["masks"], OBJECT_LABELS, g)
    assert target.shape == (4, V * g * g) and target.sum() > 0
    for name, m in maps.items():
        assert m.shape[2:] == (V, g, g), name
        assert (m >= 0).all()
        torch.testing.assert_close(m.sum(dim=(2, 3, 4)), torch.ones(m.shape[:2]))


def test_back_projection_of_patch_centres():
    # camera at (0, 0, 2) looking down (-z world), depth 2 m everywhere: every patch centre lies on z = 0
    K = torch.tensor([[100.0, 0, 63.5], [0, 100.0, 63.5], [0, 0, 1]])
    T = torch.eye(4)
    T[:3, :3] = torch.diag(torch.tensor([1.0, -1.0, -1.0]))
    T[2, 3] = 2.0
    pos = patch_centres_world(torch.full((1, 1, 128, 128), 2.0), K[None, None], T[None, None], grid=8)
    assert pos.shape == (1, 64, 3)
    torch.testing.assert_close(pos[..., 2], torch.zeros(1, 64), atol=1e-5, rtol=0)
    # first patch centre is pixel (7.5, 7.5): x = (7.5 - 63.5) / 100 * 2, y flipped by the camera's y-down axis
    torch.testing.assert_close(pos[0, 0, :2], torch.tensor([-1.12, 1.12]), atol=1e-5, rtol=0)


def test_actions_depend_on_depth_and_hand_pose(make_policy, batch):
    """The edge geometry comes from back-projected depth and the proprioceptive hand pose, not constants."""
    policy = make_policy()
    b = policy.prepare(batch)
    b["depth"] = b["depth"].clone().requires_grad_(True)
    b["proprio"] = b["proprio"].clone().requires_grad_(True)
    pred, _ = policy._actions(b)
    pred.sum().backward()
    assert b["depth"].grad.abs().sum() > 0
    assert b["proprio"].grad[:, 0:7].abs().sum() > 0  # ee position and quaternion enter the edges


def test_normalizer_maps_q01_q99_to_unit_range_and_keeps_gripper(make_policy):
    n = make_policy().normalizer
    lo, hi = n.action_q01.clone(), n.action_q99.clone()
    a = torch.stack([lo, hi])
    a[:, 6] = torch.tensor([-1.0, 1.0])
    out = n.normalize_actions(a.clone())
    varying = (hi - lo)[:6] > 1e-6
    assert torch.allclose(out[0, :6][varying], -torch.ones(int(varying.sum())))
    assert torch.allclose(out[1, :6][varying], torch.ones(int(varying.sum())))
    torch.testing.assert_close(out[:, 6], a[:, 6])
    torch.testing.assert_close(n.unnormalize_actions(out), a.clamp(-1, 1))
