"""The external envs, like the core ones, refuse to step an episode that ended: `ResetNeeded` until `reset()`."""

import json

import gymnasium as gym
import numpy as np
import pytest

import csot_bench  # noqa: F401
from csot_bench.envs.base import ResetNeeded
from csot_bench.suites import get_suite, suite_names

IDS = [get_suite(s).env_id for s in suite_names(external=True)]


@pytest.mark.parametrize("env_id", IDS)
def test_step_after_termination_raises_until_reset(env_id):
    env = gym.make(env_id, obs_mode="state")
    env.reset(seed=0)
    base = env.unwrapped
    real_step = base._native_step
    base._native_step = lambda native, action: (real_step(native, action), True)[1]
    zeros = np.zeros(base.action_dim, np.float32)
    _, reward, terminated, truncated, _ = env.step(zeros)
    assert terminated and not truncated and reward == 1.0
    with pytest.raises(ResetNeeded, match=r"call reset\(\)"):
        env.step(zeros)
    base._native_step = real_step
    env.reset(seed=0)
    env.step(zeros)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_step_after_truncation_raises_until_reset(env_id):
    env = gym.make(env_id, obs_mode="state")
    _, info = env.reset(seed=0)
    env.reset(options={"episode": {**json.loads(info["episode_spec"]), "max_steps": 1}})
    zeros = np.zeros(env.unwrapped.action_dim, np.float32)
    _, _, terminated, truncated, _ = env.step(zeros)
    assert truncated and not terminated
    with pytest.raises(ResetNeeded):
        env.step(zeros)
    env.close()
