"""Gymnasium-level properties of the external suites: check_env, exact determinism, no global-RNG use, rebuild
from a spec, input validation."""

import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import csot_bench  # noqa: F401
from csot_bench.suites import get_suite, suite_names

IDS = [get_suite(s).env_id for s in suite_names(external=True)]
ONE_TASK = {"CSOT/MetaWorld-Scene-v0": "push-v3", "CSOT/Fetch-Scene-v0": "push"}


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("split", ["train", "test"])
def test_check_env(env_id, split):
    env = gym.make(env_id, split=split)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_state_mode(env_id):
    env = gym.make(env_id, split="test", obs_mode="state", task=ONE_TASK[env_id])
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_ids_registered_with_json_kwargs():
    for env_id in IDS:
        spec = gym.spec(env_id)
        json.dumps(spec.kwargs)
        assert isinstance(spec.entry_point, str)


def _rollout(env, seed, steps=15, disturb_global=False):
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    rng = np.random.default_rng(123)
    for i in range(steps):
        if disturb_global:
            np.random.seed(1000 + i)  # noqa: NPY002  (a global-RNG user in between must not matter)
        out.append(env.step(rng.uniform(-1, 1, 4).astype(np.float32)))
    return out


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("obs_mode", ["rgbd", "state"])
def test_bit_exact_determinism(env_id, obs_mode):
    a = gym.make(env_id, split="test", level=3, obs_mode=obs_mode, task=ONE_TASK[env_id])
    b = gym.make(env_id, split="test", level=3, obs_mode=obs_mode, task=ONE_TASK[env_id])
    np.random.seed(0)  # noqa: NPY002
    run_a = _rollout(a, 5)
    np.random.seed(987654)  # noqa: NPY002
    run_b = _rollout(b, 5, disturb_global=True)
    for step_a, step_b in zip(run_a, run_b):
        assert data_equivalence(step_a, step_b, exact=True)
    a.close(), b.close()


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_episode_after_other_episodes(env_id):
    """Meta-World users report resets that differ under the same seed: here earlier episodes leave nothing behind."""
    env = gym.make(env_id, split="test", level=2, obs_mode="rgb")
    first = _rollout(env, 11, steps=5)
    for seed in (1, 2, 3):
        _rollout(env, seed, steps=5)
    again = _rollout(env, 11, steps=5)
    for step_a, step_b in zip(first, again):
        assert data_equivalence(step_a, step_b, exact=True)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_global_rng_untouched(env_id):
    env = gym.make(env_id, split="train", obs_mode="state", task=ONE_TASK[env_id])
    np.random.seed(42)  # noqa: NPY002
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    _rollout(env, 3, steps=5)
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_reset_from_spec_rebuilds_the_episode(env_id):
    env = gym.make(env_id, split="test", level=3, obs_mode="rgbd")
    obs, info = env.reset(seed=8)
    spec = info["episode_spec"]
    env.reset(seed=99)
    obs2, info2 = env.reset(options={"episode": spec})
    assert info2["episode_spec"] == spec
    assert data_equivalence(obs, obs2, exact=True)
    env.close()


def test_spec_needs_the_same_split():
    env = gym.make("CSOT/Fetch-Scene-v0", split="test", obs_mode="state", task="reach")
    _, info = env.reset(seed=1)
    train = gym.make("CSOT/Fetch-Scene-v0", split="train", obs_mode="state", task="reach")
    with pytest.raises(ValueError, match="split='test'"):
        train.reset(options={"episode": info["episode_spec"]})
    env.close(), train.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"split": "val"}, "'val'"),
        ({"level": 4}, "4"),
        ({"obs_mode": "rgb-d"}, "'rgb-d'"),
        ({"cameras": ["sideview"]}, "'sideview'"),
        ({"task": "stack"}, "'stack'"),
        ({"image_size": 8}, "8"),
    ],
)
def test_bad_kwargs_name_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("CSOT/Fetch-Scene-v0", **kwargs)


@pytest.mark.parametrize("env_id", IDS)
def test_native_action_space_and_bad_actions(env_id):
    env = gym.make(env_id, obs_mode="state", task=ONE_TASK[env_id]).unwrapped
    assert env.action_dim == 4 and env.action_space == gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        env.step(np.zeros(7, np.float32))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([0, np.nan, 0, 0], np.float32))
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_mid_episode_continues_identically(env_id):
    import pickle

    env = gym.make(env_id, split="test", level=2, obs_mode="rgb", task=ONE_TASK[env_id]).unwrapped
    _rollout(env, 5, steps=6)  # (seed 4's Fetch push episode is a success at its first step)
    clone = pickle.loads(pickle.dumps(env))
    rng = np.random.default_rng(7)
    for _ in range(6):
        action = rng.uniform(-1, 1, 4).astype(np.float32)
        out = env.step(action)
        assert data_equivalence(out, clone.step(action), exact=True)
        if out[2] or out[3]:  # the episode ended (both stepping on would raise ResetNeeded)
            break
    env.close(), clone.close()
