"""The env the SB3 baselines train on: one CSOT-Bench task in the privileged `state` observation mode.

`make_state_env` builds `gym.make(<suite id>, task=..., obs_mode="state")` (the flat vector of
`csot_bench.envs.spaces.state_vector`: proprio (15), target pose (7), reference pose (7), task and relation
one-hots) and, with `reward="dense"`, wraps it in the benchmark's `csot_bench.wrappers.DenseReward`
(`10 * success - distance(end effector, target)`): the benchmark's own reward is sparse (1 on success), which
SAC/PPO do not learn from in a few thousand steps. Evaluation never sees the shaping: csot-eval scores
`info["success"]`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import csot_bench.envs  # noqa: F401  (registers the CSOT/* ids)
from csot_bench.suites import get_suite, suite_names
from csot_bench.wrappers import DenseReward

__all__ = ["DenseReward", "make_state_env", "state_spaces"]


def make_state_env(
    task: str, suite: str = "task", split: str = "train", level: int = 2, reward: str = "dense"
) -> gym.Env:
    """One task of one suite, state observations; `reward` "dense" (shaped) or "sparse" (the benchmark's)."""
    if suite not in suite_names(external=False):
        raise ValueError(f"suite={suite!r}: expected one of {sorted(suite_names(external=False))}")
    if reward not in ("dense", "sparse"):
        raise ValueError(f"reward={reward!r}: expected 'dense' or 'sparse'")
    env = gym.make(get_suite(suite).env_id, split=split, task=task, level=level, obs_mode="state")
    return DenseReward(env) if reward == "dense" else env


def state_spaces() -> tuple[gym.spaces.Box, gym.spaces.Box]:
    """(observation, action) spaces of the state mode, without building an env (for loading checkpoints)."""
    from csot_bench.envs.spaces import STATE_DIM

    obs = gym.spaces.Box(-np.inf, np.inf, (STATE_DIM,), np.float32)
    return obs, gym.spaces.Box(-1.0, 1.0, (7,), np.float32)
