"""Every image baseline builds, trains two steps through the generic trainer, round-trips through
save/load with identical actions, and acts with (7,) actions in [-1, 1]."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from torch.utils.data import default_collate

from tests.agent.fixtures import observation
from tests.baselines.conftest import IMAGE_AGENTS, micro_config
from trirelvla_agent.policies.factory import get_config_class, get_policy_class
from trirelvla_agent.train.trainer import TrainConfig, train_stage


@pytest.mark.parametrize("name", IMAGE_AGENTS)
def test_two_train_steps_save_load_and_act(name, make_policy, tmp_path, tokenizer):
    policy, ds = make_policy(name)
    before = {k: v.clone() for k, v in policy.state_dict().items()}
    final = train_stage(policy, ds, TrainConfig(output_dir=str(tmp_path), steps=2, batch_size=2, lr=1e-3, log_every=1))
    rows = [json.loads(x) for x in (tmp_path / "train" / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [1, 2] and all(np.isfinite(r["loss"]) for r in rows)
    changed = [k for k, v in policy.state_dict().items() if not torch.equal(v, before[k])]
    assert changed, "two optimizer steps changed no weight"
    assert json.loads((final / "config.json").read_text())["type"] == name

    policy.eval()
    loaded = get_policy_class(name).from_pretrained(final, tokenizer=tokenizer)
    for k, v in policy.state_dict().items():
        assert torch.equal(v, loaded.state_dict()[k]), k
    obs = observation()
    policy.reset()
    loaded.reset()
    steps = policy.config.n_action_steps + 1  # crosses a re-plan
    a = np.stack([policy.select_action(obs) for _ in range(steps)])
    b = np.stack([loaded.select_action(obs) for _ in range(steps)])
    np.testing.assert_array_equal(a, b)
    assert a.shape == (steps, 7) and a.dtype == np.float32
    assert np.isfinite(a).all() and np.abs(a).max() <= 1.0

    batch = default_collate([ds[i] for i in (0, 7)])
    chunk = loaded.predict_action_chunk(batch)
    assert chunk.shape == (2, policy.config.chunk_size, 7) and float(chunk.abs().max()) <= 1.0


@pytest.mark.parametrize("name", IMAGE_AGENTS)
def test_config_validation_names_the_bad_value(name):
    with pytest.raises(ValueError, match="chunk_size"):
        micro_config(name, chunk_size=0)
    cls = get_config_class(name)
    with pytest.raises(ValueError, match="huge"):
        cls.from_preset("huge")
    with pytest.raises(ValueError, match="n_action_steps=9"):
        micro_config(name, chunk_size=8, n_action_steps=9)
    cfg = micro_config(name)
    assert cls.from_dict(json.loads(cfg.to_json())) == cfg  # config.json round trip


@pytest.mark.parametrize("name", IMAGE_AGENTS)
def test_missing_camera_is_named(name, make_policy):
    policy, _ = make_policy(name)
    obs = observation()
    obs.pop(f"{policy.config.cameras[0]}_rgb")
    with pytest.raises(ValueError, match=f"{policy.config.cameras[0]}_rgb"):
        policy.eval().select_action(obs)


def test_wrong_checkpoint_type_is_refused(make_policy, tmp_path, tokenizer):
    policy, _ = make_policy("openvla-oft")
    policy.save_pretrained(tmp_path / "oft")
    with pytest.raises(ValueError, match="openvla-oft"):
        get_policy_class("cogvla").from_pretrained(tmp_path / "oft", tokenizer=tokenizer)


@pytest.mark.parametrize("name", ["diffusion-policy", "octo"])
def test_select_action_keeps_the_observation_history(name, make_policy):
    policy, _ = make_policy(name, n_action_steps=1)
    policy.eval()
    a, b = observation(seed=0), observation(seed=1)
    policy.reset()
    first = policy.select_action(a)  # history [a, a]
    got = policy.select_action(b)  # history [a, b]
    keys = [k for k in policy.processor.required_keys() if k != "instruction"]
    stacked = {**b, **{k: np.stack([a[k], b[k]]) for k in keys}}
    want = policy.predict_action_chunk(stacked, batched=False)[0, 0].numpy()
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(first, policy.predict_action_chunk(a, batched=False)[0, 0].numpy())
    policy.reset()  # a new episode forgets a
    np.testing.assert_array_equal(policy.select_action(b), policy.predict_action_chunk(b, batched=False)[0, 0].numpy())


def test_trained_without_history_acts_without_history(make_policy, demo_file, tmp_path):
    """csot-train builds its dataset without obs_horizon: the policy then repeats frames when acting too."""
    from trirelvla_agent.data import DemoWindowDataset

    policy, _ = make_policy("diffusion-policy", n_action_steps=1)
    flat = DemoWindowDataset([demo_file], action_horizon=policy.config.chunk_size, keys=policy.dataset_keys)
    train_stage(policy, flat, TrainConfig(output_dir=str(tmp_path), steps=1, batch_size=2))
    assert not bool(policy.trained_with_history)
    loaded = get_policy_class("diffusion-policy").from_pretrained(tmp_path / "train" / "final")
    assert not bool(loaded.trained_with_history)
    a, b = observation(seed=0), observation(seed=1)
    loaded.select_action(a)
    np.testing.assert_array_equal(loaded.select_action(b), loaded.predict_action_chunk(b, batched=False)[0, 0].numpy())
