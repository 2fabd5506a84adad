"""DenseReward: a distance-shaped reward for reinforcement learning on the core CSOT suites.

The benchmark's own reward is sparse (1.0 on the step that succeeds, else 0.0), which off-the-shelf RL
algorithms such as SAC or PPO hardly learn from in a few thousand steps. `DenseReward` replaces it by

    reward = success_bonus * info["success"] - || end-effector position - target position ||   (metres)

with both positions as float32, the way the `state` observation stores them (end effector `obs[0:3]`, target
`obs[15:18]`). In the image modes the end effector comes from `obs["proprio"][0:3]` and the target position
from the simulator, so every observation mode gives the same rewards. Only the reward changes: observations,
termination, truncation and `info` (whose `"success"` csot-eval scores) are the env's own.

    env = DenseReward(gym.make("CSOT/Task-v0", task="reach", obs_mode="state"))
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

EE_POS, TARGET_POS = slice(0, 3), slice(15, 18)
"""Where the end-effector and target positions sit in the `state` observation vector."""


def _target_position(env: gym.Env) -> np.ndarray:
    return np.asarray(env.unwrapped.view.pos(0), dtype=np.float32)


class DenseReward(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Shaped reward `success_bonus * success - distance(end effector, target)`; see the module docstring.

    Works on the core suites (`CSOT/Scene-v0`, `CSOT/Object-v0`, `CSOT/Task-v0`, `CSOT/Compound-v0`) in every
    observation mode; the external scenes have no single target object and are refused.
    """

    def __init__(self, env: gym.Env, success_bonus: float = 10.0) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, success_bonus=success_bonus)
        gym.Wrapper.__init__(self, env)
        if not hasattr(env.unwrapped, "view"):
            raise ValueError(f"DenseReward needs a core CSOT suite env (with a target object), got {env.unwrapped}")
        self.success_bonus = success_bonus

    def distance(self, obs: Any) -> float:
        """Distance (m) between the end effector and the target in the state that `obs` shows."""
        if isinstance(obs, np.ndarray):
            ee, target = obs[EE_POS], obs[TARGET_POS]
        else:
            ee, target = obs["proprio"][EE_POS], _target_position(self.env)
        return float(np.linalg.norm(ee - target))

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        shaped = self.success_bonus * float(info.get("success", reward > 0)) - self.distance(obs)
        return obs, shaped, terminated, truncated, info
