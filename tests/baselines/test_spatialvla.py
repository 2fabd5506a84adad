"""SpatialVLA: Ego3D positions back-projected from depth, adaptive action grids fitted to the data and saved."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from safetensors.torch import load_file
from torch.utils.data import default_collate

from tests.agent.fixtures import observation
from tests.baselines.test_overfit import overfit
from trirelvla_agent.policies.factory import get_policy_class
from trirelvla_agent.policies.spatialvla.ego3d import ego3d_positions
from trirelvla_agent.policies.spatialvla.grids import ActionGrid

GRIP = 6


def _K(f: float, cx: float, cy: float) -> torch.Tensor:
    return torch.tensor([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]])


def test_ego3d_back_projects_each_patch_centre():
    H = W = 64
    grid = 4  # 16-pixel patches
    depth = torch.full((1, 1, H, W), 2.0)
    depth[..., :16, 16:32] = 4.0  # patch (row 0, col 1) farther away
    K = _K(100.0, 31.5, 31.5).view(1, 1, 3, 3)
    xyz = ego3d_positions(depth, K, grid)
    assert xyz.shape == (1, 16, 3)
    # patch (row 0, col 0): centre pixel (7.5, 7.5), depth 2
    torch.testing.assert_close(xyz[0, 0], torch.tensor([(7.5 - 31.5) / 100 * 2, (7.5 - 31.5) / 100 * 2, 2.0]))
    # patch (row 0, col 1): centre (23.5, 7.5), depth 4
    torch.testing.assert_close(xyz[0, 1], torch.tensor([(23.5 - 31.5) / 100 * 4, (7.5 - 31.5) / 100 * 4, 4.0]))
    # projecting back lands on each patch centre (row-major order)
    u = 100 * xyz[0, :, 0] / xyz[0, :, 2] + 31.5
    v = 100 * xyz[0, :, 1] / xyz[0, :, 2] + 31.5
    centres = torch.arange(4) * 16 + 7.5
    torch.testing.assert_close(u, centres.repeat(4))
    torch.testing.assert_close(v, centres.repeat_interleave(4))


def test_ego3d_is_egocentric_and_clips_bad_depth():
    depth = torch.full((2, 2, 32, 32), 1.0)
    depth[1, 0] = float("inf")
    K = torch.stack([_K(50.0, 15.5, 15.5), _K(80.0, 10.0, 12.0)]).expand(2, 2, 3, 3)
    xyz = ego3d_positions(depth, K, 2, max_depth=3.0)
    assert xyz.shape == (2, 8, 3)
    torch.testing.assert_close(xyz[1, :4, 2], torch.full((4,), 3.0))  # inf -> max_depth
    # the second view uses its own intrinsics: patch (0, 0) centre (7.5, 7.5)
    torch.testing.assert_close(xyz[0, 4], torch.tensor([(7.5 - 10.0) / 80.0, (7.5 - 12.0) / 80.0, 1.0]))
    with pytest.raises(ValueError, match="intrinsics"):
        ego3d_positions(depth, K[:, :1], 2)


def test_policy_features_depend_on_depth(make_policy):
    policy, ds = make_policy("spatialvla")
    b = policy.eval().prepare(default_collate([ds[i] for i in (0, 5)]))
    assert b["depth"].shape == (2, 2, 128, 128) and b["intrinsics"].shape == (2, 2, 3, 3)
    p1, _ = policy.prefix(b)
    p2, _ = policy.prefix({**b, "depth": b["depth"] * 1.5})
    L = b["input_ids"].shape[1]
    torch.testing.assert_close(p1[:, :L], p2[:, :L])  # text unchanged
    assert not torch.allclose(p1[:, L:], p2[:, L:])  # visual tokens carry the 3D positions


def _stats(mean, std):
    mean, std = np.asarray(mean, np.float32), np.asarray(std, np.float32)
    return {"mean": mean, "std": std, "q01": mean - 3 * std, "q99": mean + 3 * std}


def test_grid_cells_are_equally_probable_under_the_fitted_gaussian():
    from trirelvla_agent.policies.common.processor import Normalizer

    rng = np.random.default_rng(0)
    mean = np.array([0.1, -0.2, 0.0, 0.05, 0.0, -0.1, 0.0])
    std = np.array([0.2, 0.1, 0.3, 0.05, 0.1, 0.2, 1.0])
    stats = _stats(mean, std)
    stats["q01"][GRIP], stats["q99"][GRIP] = -1.0, 1.0
    norm = Normalizer(7, 15)
    norm.set_stats({"actions": stats, "proprio": {"mean": np.zeros(15), "std": np.ones(15)}})
    grid = ActionGrid(7, 16)
    uniform = grid.edges.clone()
    grid.fit(stats, norm)
    assert bool(grid.fitted) and not torch.allclose(grid.edges[:6], uniform[:6])
    a = rng.normal(mean, std, size=(20000, 7)).astype(np.float32)
    a[:, GRIP] = rng.choice([-1.0, 1.0], size=len(a))
    an = norm.normalize_actions(torch.from_numpy(a))
    ids = grid.encode(an)
    inside = (an[:, :6].abs() < 1).all(1)  # within q01/q99 (here +-3 std)
    for d in range(6):
        frac = torch.bincount(ids[inside, d], minlength=16).float() / inside.sum()
        assert float((frac - 1 / 16).abs().max()) < 0.012, (d, frac)  # equal probability cells
        assert float(grid.widths()[d, 7]) < float(grid.widths()[d, 0])  # finer near the mode
    dec = grid.decode(ids)
    w = grid.widths().gather(1, ids.T).T  # width of each value's cell
    assert bool(((dec[:, :6] - an[:, :6]).abs() <= w[:, :6] / 2 + 1e-6).all())  # round trip within the cell
    torch.testing.assert_close(dec[:, GRIP], an[:, GRIP])  # two gripper cells decode exactly
    assert set(ids[:, GRIP].tolist()) == {0, 15}


def test_a_constant_dimension_gets_uniform_cells():
    from trirelvla_agent.policies.common.processor import Normalizer

    stats = _stats([0.0] * 7, [0.0, 0.1, 0.1, 0.1, 0.1, 0.1, 1.0])
    grid = ActionGrid(7, 8)
    grid.fit(stats, Normalizer(7, 15))
    torch.testing.assert_close(grid.edges[0], torch.linspace(-1, 1, 9)[1:-1])
    with pytest.raises(ValueError, match="std"):
        grid.fit({"mean": np.zeros(7), "q01": np.zeros(7), "q99": np.ones(7)}, Normalizer(7, 15))


def test_grids_are_fitted_at_set_normalization_and_saved_with_the_weights(make_policy, tmp_path, tokenizer):
    policy, ds = make_policy("spatialvla")
    assert bool(policy.grid.fitted)
    policy.eval().save_pretrained(tmp_path / "s")
    saved = load_file(str(tmp_path / "s" / "model.safetensors"))
    torch.testing.assert_close(saved["grid.edges"], policy.grid.edges)
    loaded = get_policy_class("spatialvla").from_pretrained(tmp_path / "s", tokenizer=tokenizer)
    torch.testing.assert_close(loaded.grid.centres, policy.grid.centres)
    obs = observation()
    policy.reset()
    loaded.reset()
    a = np.stack([policy.select_action(obs) for _ in range(3)])
    np.testing.assert_array_equal(a, np.stack([loaded.select_action(obs) for _ in range(3)]))
    chunk = policy.predict_action_chunk(obs, batched=False)
    assert chunk.shape == (1, 2, 7)
    assert set(chunk[0, :, GRIP].tolist()) <= {-1.0, 1.0}


def test_training_targets_are_the_grid_tokens(make_policy):
    policy, ds = make_policy("spatialvla")
    b = policy.train().prepare(default_collate([ds[i] for i in (0, 3)]))
    loss, logs = policy.compute_loss(b)
    assert np.isfinite(logs["loss_ce"]) and 0.0 <= logs["token_acc"] <= 1.0
    assert abs(logs["loss_ce"] - np.log(16)) < 1.5  # cross-entropy over 16 cells at initialisation


def test_depth_and_intrinsics_are_required(make_policy):
    policy, _ = make_policy("spatialvla")
    assert type(policy).obs_mode == "rgbd" and not type(policy).privileged
    obs = observation()
    obs.pop("wrist_depth")
    with pytest.raises(ValueError, match="wrist_depth"):
        policy.eval().select_action(obs)
    obs = observation()
    obs["agentview_intrinsics"] = np.eye(4)
    with pytest.raises(ValueError, match="agentview_intrinsics"):
        policy.select_action(obs)


@pytest.mark.slow
def test_spatialvla_overfits_a_few_windows(make_policy):
    overfit("spatialvla", make_policy)
