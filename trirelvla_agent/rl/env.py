"""The env the SB3 baselines train on: one CSOT-Bench task in the privileged `state` observation mode.

`make_state_env` builds `gym.make(<suite id>, task=..., obs_mode="state")` (the flat vector of
`csot_bench.envs.spaces.state_vector`: proprio (15), target pose (7), reference pose (7), task and relation
one-hots) and, with `reward="dense"`, wraps it in `DenseReward`: the benchmark's own reward is sparse (1 on
success), which SAC/PPO do not learn from in a few thousand steps. Evaluation never sees the shaping: csot-eval
scores `info["success"]`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

import csot_bench.envs  # noqa: F401  (registers the CSOT/* ids)
from csot_bench.envs.registration import SUITE_IDS

EE_POS, TARGET_POS = slice(0, 3), slice(15, 18)
"""Where the end-effector and target positions sit in the state vector."""


class DenseReward(gym.Wrapper):
    """reward = success_bonus * success - distance(end effector, target) (metres)."""

    def __init__(self, env: gym.Env, success_bonus: float = 10.0) -> None:
        super().__init__(env)
        self.success_bonus = success_bonus

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        dist = float(np.linalg.norm(obs[EE_POS] - obs[TARGET_POS]))
        shaped = self.success_bonus * float(info.get("success", reward > 0)) - dist
        return obs, shaped, terminated, truncated, info


def make_state_env(
    task: str, suite: str = "task", split: str = "train", level: int = 2, reward: str = "dense"
) -> gym.Env:
    """One task of one suite, state observations; `reward` "dense" (shaped) or "sparse" (the benchmark's)."""
    if suite not in SUITE_IDS:
        raise ValueError(f"suite={suite!r}: expected one of {sorted(SUITE_IDS)}")
    if reward not in ("dense", "sparse"):
        raise ValueError(f"reward={reward!r}: expected 'dense' or 'sparse'")
    env = gym.make(SUITE_IDS[suite], split=split, task=task, level=level, obs_mode="state")
    return DenseReward(env) if reward == "dense" else env


def state_spaces() -> tuple[gym.spaces.Box, gym.spaces.Box]:
    """(observation, action) spaces of the state mode, without building an env (for loading checkpoints)."""
    from csot_bench.envs.spaces import STATE_DIM

    obs = gym.spaces.Box(-np.inf, np.inf, (STATE_DIM,), np.float32)
    return obs, gym.spaces.Box(-1.0, 1.0, (7,), np.float32)
