"""The `Agent` contract of the evaluation harness (`csot_bench.eval`).

Per episode the harness calls `seed(s)` (a seed derived from `--seed`, the list and the episode index, so a
result depends neither on sharding nor on which worker ran it), then `reset()`, then `bind(env)` for privileged
agents only, then `act(obs)` once per step until the episode ends.

What `obs` holds (the evaluation protocol; README.md, section "Evaluation"):
- non-privileged, `obs_mode` "rgb" / "rgbd": the env's observation dict without any `<cam>_mask` key: `<cam>_rgb`,
  `proprio`, `instruction` and, for "rgbd", `<cam>_depth`, `<cam>_intrinsics`, `<cam>_extrinsics`.
- non-privileged, `obs_mode` "state": no images at all, only `{"proprio": (15,), "instruction": str}` (the
  simulator state vector is withheld).
- privileged (`privileged = True`): the env's observation unchanged (masks; the flat state vector for "state"),
  and `bind(env)` gives access to the simulator. Results of a privileged agent say `privileged: true`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

AGENT_OBS_MODES = ("rgb", "rgbd", "state")


class Agent:
    """Base class of everything `csot-eval` scores; subclasses override `act` (and `reset` if stateful)."""

    name: str = "agent"
    """Name the results and leaderboard entries carry."""
    version: str = "0"
    """Version of the agent's code or weights, recorded in submissions."""
    privileged: bool = False
    """True if the agent reads masks or simulator state (its results are then marked privileged)."""
    obs_mode: str = "rgb"
    """What the agent needs from the env: "rgb", "rgbd", or "state" (no rendering; see the module docstring)."""
    requires_checkpoint: bool = False
    """True if the agent cannot act without weights (`--checkpoint DIR`)."""
    action_dim: int | None = 7
    """Size of the actions the agent emits (the core suites' 7-D end-effector delta); None: any (the harness sets
    `action_size`). csot-eval refuses, saying why, a suite whose action space the agent does not fit."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def seed(self, seed: int | list[int]) -> None:
        """Reseed the agent's own generator (called by the harness before every episode)."""
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        """Forget the previous episode (called before every episode)."""

    def bind(self, env: Any) -> None:
        """Privileged agents only: the unwrapped `SuiteEnv` after each reset (its `view` and `episode`)."""

    def act(self, obs: Any) -> np.ndarray:
        """The next action, shape (7,), in [-1, 1] (see `SuiteEnv`'s action table)."""
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """What results and submissions record about the agent."""
        return {
            "name": self.name,
            "version": str(self.version),
            "privileged": bool(self.privileged),
            "obs_mode": self.obs_mode,
        }


def check_agent(agent: Any) -> None:
    """Raise ValueError if `agent` does not follow the contract (a plugin's factory returned something else)."""
    for attr in ("name", "privileged", "obs_mode", "reset", "act"):
        if not hasattr(agent, attr):
            raise ValueError(f"agent {agent!r} has no attribute {attr!r}; subclass csot_bench.agents.Agent")
    if agent.obs_mode not in AGENT_OBS_MODES:
        raise ValueError(f"agent {agent.name!r} has obs_mode {agent.obs_mode!r}; valid: {list(AGENT_OBS_MODES)}")
