"""Gymnasium-level properties of every registered suite: check_env, determinism, pickling, vector envs, bad input."""

import json
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import csot_bench  # noqa: F401
from csot_bench.suites import get_suite, suite_names

IDS = [get_suite(s).env_id for s in suite_names(external=False)]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("split", ["train", "test"])
def test_check_env(env_id, split):
    env = gym.make(env_id, split=split)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_check_env_state_mode():
    env = gym.make("CSOT/Task-v0", split="test", obs_mode="state")
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def _rollout(env, seed, steps=25):
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    rng = np.random.default_rng(123)
    for _ in range(steps):
        out.append(env.step(rng.uniform(-1, 1, 7).astype(np.float32)))
    return out


@pytest.mark.parametrize("obs_mode", ["rgbd", "state"])
def test_bit_exact_determinism(obs_mode):
    a = gym.make("CSOT/Compound-v0", split="test", obs_mode=obs_mode)
    b = gym.make("CSOT/Compound-v0", split="test", obs_mode=obs_mode)
    for step_a, step_b in zip(_rollout(a, 5), _rollout(b, 5)):
        assert data_equivalence(step_a, step_b, exact=True)
    a.close(), b.close()


def test_reset_from_spec_rebuilds_the_episode():
    env = gym.make("CSOT/Object-v0", split="test")
    obs, info = env.reset(seed=3)
    spec = info["episode_spec"]
    env.reset(seed=99)  # another episode (and model) in between
    obs2, info2 = env.reset(options={"episode": spec})
    assert data_equivalence(obs, obs2, exact=True)
    assert info2["episode_spec"] == spec
    assert json.loads(spec)["suite"] == "object"
    env.close()


def test_pickle_round_trip_continues_identically():
    env = gym.make("CSOT/Scene-v0", split="test")
    env.reset(seed=1)
    env.step(np.full(7, 0.3, np.float32))
    clone = pickle.loads(pickle.dumps(env))
    action = np.array([0.5, -0.2, -0.4, 0.1, 0.0, 0.2, 1.0], np.float32)
    for _ in range(3):
        assert data_equivalence(env.step(action), clone.step(action), exact=True)
    env.close(), clone.close()


def _make_scene():  # module-level, so a spawned worker re-imports this module (and with it csot_bench)
    return gym.make("CSOT/Scene-v0")


def test_async_vector_env():
    # spawn, not fork: a forked child inherits the parent's EGL state and can hang in Mesa
    envs = gym.vector.AsyncVectorEnv([_make_scene, _make_scene], context="spawn")
    obs, info = envs.reset(seed=[0, 1])
    assert obs["agentview_rgb"].shape == (2, 128, 128, 3)
    assert not np.array_equal(obs["agentview_rgb"][0], obs["agentview_rgb"][1])
    obs, rew, term, trunc, info = envs.step(np.zeros((2, 7), np.float32))
    assert obs["wrist_mask"].shape == (2, 128, 128)
    envs.close()


@pytest.mark.parametrize(
    "bad,message",
    [
        ({"split": "val"}, "valid values: ['train', 'test']"),
        ({"level": 4}, "valid values: [1, 2, 3]"),
        ({"task": "juggle"}, "valid values: ['reach'"),
        ({"cameras": ["agentview", "fisheye"]}, "unknown camera 'fisheye'"),
        ({"obs_mode": "pointcloud"}, "unknown obs_mode"),
        ({"image_size": 3}, "image_size"),
    ],
)
def test_bad_kwargs_name_the_valid_values(bad, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("(", r"\(")):
        gym.make("CSOT/Scene-v0", **bad)


def test_task_suite_lists_valid_tasks_per_level():
    with pytest.raises(ValueError, match="valid values"):
        gym.make("CSOT/Task-v0", split="test", level=2, task="lift")


@pytest.mark.parametrize(
    "action,message",
    [
        (np.full(7, np.nan), "non-finite"),
        (np.array([0, 0, np.inf, 0, 0, 0, 0]), "non-finite"),
        (np.zeros(6), "shape"),
    ],
)
def test_bad_actions_raise(action, message):
    env = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_out_of_range_actions_are_clipped():
    a = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    b = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    a.reset(seed=2), b.reset(seed=2)
    big = np.array([5, -5, 3, 2, -2, 9, 4], np.float32)
    assert np.array_equal(a.step(big)[0], b.step(np.clip(big, -1, 1))[0])


def test_physics_instability_ends_the_episode_with_a_flag():
    env = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    env.reset(seed=0)
    env.step(np.zeros(7))
    env.data.qvel[env.scene.obj_dof[0]] = 1e12  # blow the target object up
    physics = env.state_layout()["physics"]
    good = env.get_state()[physics]
    obs, reward, terminated, truncated, info = env.step(np.zeros(7))
    assert truncated and not terminated and info["physics_unstable"]
    assert np.isfinite(obs).all()
    assert np.array_equal(env.get_state()[physics], good), "the last valid state is kept, not MuJoCo's automatic reset"
    ok = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    ok.reset(seed=0)
    assert "physics_unstable" not in ok.step(np.zeros(7))[4]
