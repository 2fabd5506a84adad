"""The `random` agent: uniform actions in [-1, 1]^7 from its own seeded generator (a lower bound)."""

from __future__ import annotations

from typing import Any

import numpy as np

from csot_bench.agents.base import Agent
from csot_bench.labels import ACTION_DIM


class RandomAgent(Agent):
    """Reads nothing: obs_mode "state" only so that no image is rendered; not privileged."""

    name = "random"
    version = "1"
    privileged = False
    obs_mode = "state"

    def act(self, obs: Any) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, size=ACTION_DIM).astype(np.float32)


def make_random_agent(checkpoint: str | None = None, seed: int = 0, **kwargs: Any) -> RandomAgent:
    if kwargs:
        raise ValueError(f"the random agent takes no options, got {sorted(kwargs)}")
    return RandomAgent(seed)
