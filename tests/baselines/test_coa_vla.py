"""CoA-VLA: affordance targets from a demo's privileged data (and masked where they cannot be derived), the chain
of affordances, and an evaluation path that reads only what a non-privileged agent gets."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from torch.utils.data import default_collate

from csot_bench.sim.shapes import footprint
from csot_bench.tasks.base import RELATION_GAP
from tests.agent.fixtures import observation
from trirelvla_agent.policies.coa_vla.affordance import AFFORDANCES, ROBOT_QPOS, affordance_targets, object_positions
from trirelvla_agent.policies.common.losses import l1_action_loss
from trirelvla_agent.policies.factory import get_policy_class

T, H = 6, 3


def _obj(role, xy, shape="box", size=(0.02, 0.02, 0.02), scale=1.0):
    return {"role": role, "xy": list(xy), "shape": shape, "size": list(size), "scale": scale}


def _demo(task="place-beside", relation="left of"):
    """A spec with a target and a reference, flat states holding them, a moving end effector."""
    spec = {"task": task, "relation": relation,
            "objects": [_obj("target", (0.1, 0.2)), _obj("reference", (-0.1, 0.0), size=(0.03, 0.04, 0.01))]}  # fmt: skip
    states = np.zeros((T, 1 + ROBOT_QPOS + 14 + 30))
    for t in range(T):
        for i, (x, y) in enumerate(((0.1, 0.2), (-0.1, 0.0))):
            states[t, 1 + ROBOT_QPOS + 7 * i : 1 + ROBOT_QPOS + 7 * i + 3] = (x, y + 0.01 * t * (i == 0), 0.02)
    proprio = np.zeros((T, 15), np.float32)
    proprio[:, 0] = 0.05 * np.arange(T)  # ee moves along +x
    proprio[:, 2] = 0.2
    actions = np.zeros((T, 7), np.float32)
    actions[:, 6] = [-1, -1, -1, 1, 1, 1]
    return spec, states, proprio, actions


def test_targets_of_a_known_spec_and_state():
    spec, states, proprio, actions = _demo()
    out = affordance_targets(spec, states, proprio, actions, H)
    assert out["aff_valid"][:5].all() and out["aff_valid"][5, :3].all()
    assert {k: v.shape[1] for k, v in out.items() if k != "aff_valid"} == {
        f"aff_{k}": n for k, n in AFFORDANCES.items()
    }
    np.testing.assert_allclose(out["aff_object"][2], [0.1, 0.22, 0.02], atol=1e-6)
    np.testing.assert_allclose(out["aff_grasp"][2, :3], [0.1 - 0.1, 0.22, 0.02 - 0.2], atol=1e-6)
    # gripper closed at the chunk's last step t + H - 1 (closing from step 3 on)
    np.testing.assert_array_equal(out["aff_grasp"][:, 3], [0, 1, 1, 1, 1, 1])
    gap = footprint("box", (0.02, 0.02, 0.02), 1.0) + footprint("box", (0.03, 0.04, 0.01), 1.0) + RELATION_GAP / 2
    np.testing.assert_allclose(out["aff_spatial"][0], [-0.1, 0.0 + gap, 0.02], atol=1e-6)  # left of = +y
    np.testing.assert_allclose(out["aff_movement"][:5], np.tile([1.0, 0.0, 0.0], (5, 1)), atol=1e-6)
    assert not out["aff_valid"][5, 3]  # the last frame does not move: masked, not a zero target


@pytest.mark.parametrize(
    ("task", "relation", "goal"),
    [("place-on", "on", [-0.1, 0.0, 0.02]), ("reach", None, [0.1, 0.2, 0.02]), ("lift", None, [0.1, 0.2, 0.10])],
)
def test_goal_region_of_each_kind_of_task(task, relation, goal):
    spec, states, proprio, actions = _demo(task, relation)
    out = affordance_targets(spec, states, proprio, actions, H)
    np.testing.assert_allclose(out["aff_spatial"][0], goal, atol=1e-6)


def test_underivable_targets_are_masked():
    spec, states, proprio, actions = _demo()
    # no objects in the spec (the agent tests' fixture files): the object chain is masked, movement is kept
    out = affordance_targets({"seed": 0}, np.zeros((T, 4)), proprio, actions, H)
    assert not out["aff_valid"][:, :3].any() and out["aff_valid"][:5, 3].all()
    assert not out["aff_object"].any() and not out["aff_spatial"].any()
    # a state that does not hold the objects where the spec starts them (another layout)
    shifted = np.roll(states, 3, axis=1)
    assert object_positions(spec, shifted) is None
    assert not affordance_targets(spec, shifted, proprio, actions, H)["aff_valid"][:, :3].any()
    # an unknown relation or a missing reference: only the spatial term is masked
    for s in ({**spec, "relation": "under"}, {**spec, "objects": spec["objects"][:1]}):
        valid = affordance_targets(s, states, proprio, actions, H)["aff_valid"]
        assert valid[:, :2].all() and not valid[:, 2].any()
    with pytest.raises(ValueError, match="frames"):
        affordance_targets(spec, states[:3], proprio, actions, H)


def test_layout_matches_the_simulator_state():
    """The object positions read from `env.get_state()` are the simulator's."""
    import gymnasium as gym

    import csot_bench  # noqa: F401  (registers the envs)

    env = gym.make("CSOT/Scene-v0", obs_mode="state", task="push").unwrapped
    env.reset(seed=0)
    spec = json.loads(json.dumps(env.episode.to_dict()))
    states = [env.get_state()]
    for a in np.random.default_rng(0).uniform(-1, 1, (3, 7)):
        env.step(a)
        states.append(env.get_state())
    pos = object_positions(spec, np.stack(states))
    assert pos is not None
    np.testing.assert_allclose(pos[-1], np.stack([env.view.pos(i) for i in range(len(spec["objects"]))]), atol=1e-9)
    env.close()


def test_training_dataset_adds_the_targets(make_policy):
    policy, ds = make_policy("coa-vla")
    train = policy.training_dataset(ds)
    assert len(train) == len(ds) and train.stats is ds.stats
    item = train[3]
    assert item["aff_valid"].shape == (4,) and item["aff_object"].shape == (3,)
    assert not item["aff_valid"][:3].any()  # the fixture's spec has no objects: masked
    with pytest.raises(TypeError, match="DemoWindowDataset"):
        policy.training_dataset([1, 2])


def test_affordance_losses_are_masked_not_zero_filled(make_policy, caplog):
    policy, ds = make_policy("coa-vla")
    train = policy.train().training_dataset(ds)
    b = policy.prepare(default_collate([train[i] for i in (0, 5, 9)]))
    actions, preds = policy._run(b)
    l1 = float(l1_action_loss(actions, b["actions"], b["action_is_pad"]).detach())
    none = {**b, "aff_valid": torch.zeros_like(b["aff_valid"])}
    loss, logs = policy.compute_loss(none)
    assert abs(float(loss.detach()) - l1) < 1e-6 and logs["valid_object"] == 0.0
    head = policy.chain.stages[0].head[1].weight
    (masked_grad,) = torch.autograd.grad(loss, head)
    (l1_grad,) = torch.autograd.grad(l1_action_loss(policy._run(b)[0], b["actions"], b["action_is_pad"]), head)
    torch.testing.assert_close(masked_grad, l1_grad)  # masked terms add no gradient
    full = {**b, "aff_valid": torch.ones_like(b["aff_valid"]), "aff_object": torch.full((3, 3), 0.3)}
    loss, logs = policy.compute_loss(full)
    assert float(loss.detach()) > l1 and logs["loss_object"] > 0 and logs["valid_object"] == 1.0
    loss.backward()
    assert policy.chain.stages[0].head[1].weight.grad.abs().sum() > 0
    plain = policy.prepare(default_collate([ds[i] for i in (0, 5, 9)]))  # no targets at all
    with caplog.at_level("WARNING"):
        loss, logs = policy.compute_loss(plain)
    assert "no affordance targets" in caplog.text and set(logs) == {"loss_l1"}


def test_each_affordance_is_conditioned_on_the_previous(make_policy):
    policy, ds = make_policy("coa-vla")
    b = policy.eval().prepare(default_collate([ds[i] for i in (0, 5)]))
    _, preds = policy._run(b)
    assert list(preds) == list(AFFORDANCES)
    with torch.no_grad():
        policy.chain.stages[0].head[1].bias.add_(1.0)  # change only the object prediction
    _, moved = policy._run(b)
    for name in AFFORDANCES:
        assert not torch.allclose(preds[name], moved[name]), name  # every later stage sees it
    out = policy.predict_affordances(observation(), batched=False)
    assert out["grasp"].shape == (1, 4) and 0 <= float(out["grasp"][0, 3]) <= 1
    torch.testing.assert_close(out["movement"].norm(dim=-1), torch.ones(1))


class RecordingObs(dict):
    """An observation that records every key read."""

    def __init__(self, *a, **k) -> None:
        super().__init__(*a, **k)
        self.read: set[str] = set()

    def __getitem__(self, key):
        self.read.add(key)
        return super().__getitem__(key)

    def get(self, key, default=None):
        self.read.add(key)
        return super().get(key, default)


def test_eval_path_reads_no_privileged_keys(make_policy, tmp_path):
    from csot_bench.eval.submit import agent_access, implied_privileged
    from trirelvla_agent.eval_agent import load_agent

    policy, _ = make_policy("coa-vla")
    policy.eval().save_pretrained(tmp_path / "c")
    agent = load_agent("coa-vla", str(tmp_path / "c"))
    obs = RecordingObs(observation(with_masks=True))
    obs["state"] = np.zeros(10)
    agent.reset()
    for _ in range(5):
        assert agent.act(obs).shape == (7,)
    assert obs.read == {"agentview_rgb", "wrist_rgb", "proprio", "instruction"}, obs.read
    access = agent_access(agent, "coa-vla", ("agentview", "wrist"))
    assert access["obs_mode"] == "rgb" and not implied_privileged(access)
    assert get_policy_class("coa-vla").obs_mode == "rgb" and not get_policy_class("coa-vla").privileged


def test_config_errors_name_the_field(make_policy):
    with pytest.raises(ValueError, match="chain_heads"):
        make_policy("coa-vla", chain_dim=33)
    with pytest.raises(ValueError, match="affordance_weight"):
        make_policy("coa-vla", affordance_weight=-1.0)


@pytest.mark.slow
def test_coa_vla_overfits_a_few_windows_with_its_affordances(make_policy):
    policy, ds = make_policy("coa-vla", seed=0)
    train = policy.training_dataset(ds)
    b = policy.prepare(default_collate([train[i] for i in (0, 4, 8, 12, 16, 20)]))
    opt = torch.optim.AdamW(policy.parameters(), lr=2e-3, weight_decay=0.0)
    policy.train()
    with torch.no_grad():
        first, first_logs = policy.compute_loss(b)
    torch.manual_seed(0)
    for _ in range(150):
        loss, _ = policy(b)
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        final, logs = policy.compute_loss(b)
    assert float(final) * 5.0 <= float(first), (float(first), float(final))
    assert logs["loss_movement"] * 5.0 <= first_logs["loss_movement"]  # the supervised affordance is learnt
