"""The `random` agent: uniform actions in [-1, 1]^7 from its own seeded generator (a lower bound)."""

from __future__ import annotations

from typing import Any

import numpy as np

from csot_bench.agents.base import AGENT_OBS_MODES, Agent
from csot_bench.labels import ACTION_DIM


class RandomAgent(Agent):
    """Reads nothing: obs_mode "state" by default so that no image is rendered; not privileged.

    `obs_mode="rgb"` or `"rgbd"` makes the env render anyway (the cost an image agent's evaluation pays, for
    `benchmarks/eval_speed.py`); the actions are the same.
    """

    name = "random"
    version = "1"
    privileged = False
    obs_mode = "state"
    action_dim = None
    """Any action size: the harness sets `action_size` to the env's (7 on the core suites, 4 on Meta-World/Fetch)."""
    action_size = ACTION_DIM

    def __init__(self, seed: int = 0, obs_mode: str = "state"):
        super().__init__(seed)
        if obs_mode not in AGENT_OBS_MODES:
            raise ValueError(f"obs_mode {obs_mode!r} is not one of {list(AGENT_OBS_MODES)}")
        self.obs_mode = obs_mode

    def act(self, obs: Any) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, size=self.action_size).astype(np.float32)


def make_random_agent(
    checkpoint: str | None = None, seed: int = 0, obs_mode: str = "state", **kwargs: Any
) -> RandomAgent:
    if kwargs:
        raise ValueError(f"the random agent takes only obs_mode, got {sorted(kwargs)}")
    return RandomAgent(seed, obs_mode)
