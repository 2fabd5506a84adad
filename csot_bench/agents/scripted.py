"""The `scripted` agent: the task experts of `csot_bench.experts` acting on simulator state (privileged).

It is an upper bound of what the benchmark's episodes allow, not a policy: it reads object poses through
`bind(env)`, so its results are marked privileged and the leaderboard lists it apart.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from csot_bench.agents.base import Agent
from csot_bench.experts.scripted import EXPERTS


class ScriptedAgent(Agent):
    """Runs `EXPERTS[episode.task]` with a generator from the agent's per-episode seed."""

    name = "scripted"
    version = "1"
    privileged = True
    obs_mode = "state"

    def __init__(self, seed: int = 0):
        super().__init__(seed)
        self._env = None
        self._expert = None

    def reset(self) -> None:
        self._env, self._expert = None, None

    def bind(self, env: Any) -> None:
        self._env = env
        self._expert = EXPERTS[env.episode.task](self.rng)

    def act(self, obs: Any) -> np.ndarray:
        if self._expert is None:
            raise RuntimeError("the scripted agent acts on simulator state: bind(env) must follow every reset()")
        return self._expert.act(self._env.view, self._env.episode).astype(np.float32)


def make_scripted_agent(checkpoint: str | None = None, seed: int = 0, **kwargs: Any) -> ScriptedAgent:
    if kwargs:
        raise ValueError(f"the scripted agent takes no options, got {sorted(kwargs)}")
    return ScriptedAgent(seed)
