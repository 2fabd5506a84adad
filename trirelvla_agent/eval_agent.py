"""Every agent of `trirelvla_agent.policies` as a `csot_bench.agents.Agent`, for `csot-eval --agent NAME`.

`agent_entries()` is the package's one entry point of the group `csot_bench.agents`:

    [project.entry-points."csot_bench.agents"]
    trirelvla_agent = "trirelvla_agent.eval_agent:agent_entries"

It lists the policy folders (their configurations only, no torch) and gives each agent the one generic factory
`load_agent(name, checkpoint, seed=0, device="cpu")`: the policy class's `from_pretrained`, behind `LearnedAgent`,
whose `reset()` clears the policy's queues and `act(obs)` calls `select_action(obs)` and returns a (7,) float32
array clipped to [-1, 1]. `obs_mode` and `privileged` are the policy class's. `checkpoint` may be a checkpoint
folder (with `config.json`) or a `csot-train` output folder, whose last stage's `final/` is used.

One error path for every agent: a checkpoint that is missing a file, truncated or corrupt (unreadable
safetensors, a `config.json` that does not parse, weights that do not fit the configuration) raises
`CheckpointError`, the registry's `AgentError`, whose message names the file or folder; csot-eval prints it as
one line and exits 2.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from csot_bench.agents.base import Agent
from csot_bench.agents.registry import AgentEntry, AgentError, MissingCheckpointError
from trirelvla_agent.policies.factory import available_agents, get_policy_class


class CheckpointError(AgentError):
    """An agent's checkpoint cannot be loaded (missing file, truncated, corrupt, not matching its config)."""


def resolve_checkpoint(checkpoint: str | Path) -> Path:
    """A folder with `config.json`, or the `final/` of the last stage of a csot-train output folder."""
    p = Path(checkpoint)
    if (p / "config.json").is_file():
        return p
    finals = sorted(p.glob("*/final/config.json"))
    if not finals:
        raise MissingCheckpointError(f"{p} is neither a checkpoint (no config.json) nor a csot-train output folder")
    return finals[-1].parent


class LearnedAgent(Agent):
    """A `PreTrainedPolicy` behind the harness's `Agent` contract."""

    requires_checkpoint = True

    def __init__(self, name: str, policy: Any, checkpoint: str, seed: int = 0) -> None:
        super().__init__(seed)
        self.name, self.policy, self.checkpoint = name, policy, checkpoint
        self.version = Path(checkpoint).resolve().name
        self.obs_mode = type(policy).obs_mode
        self.privileged = bool(type(policy).privileged)

    def reset(self) -> None:
        self.policy.reset()

    def act(self, obs: Any) -> np.ndarray:
        action = np.asarray(self.policy.select_action(obs), dtype=np.float32).reshape(-1)
        if action.shape != (7,):
            raise ValueError(f"{self.name}: policy returned an action of shape {action.shape}, expected (7,)")
        return np.clip(action, -1.0, 1.0)


def load_agent(
    name: str, checkpoint: str | None = None, seed: int = 0, device: str = "cpu", **kwargs: Any
) -> LearnedAgent:
    """Agent `name` loaded from `checkpoint` (a MissingCheckpointError without one)."""
    if kwargs:
        raise ValueError(f"agent {name!r} takes only seed and device, got {sorted(kwargs)}")
    if checkpoint is None:
        raise MissingCheckpointError(
            f"agent {name!r} needs weights: pass --checkpoint DIR (train one with csot-train --agent {name})"
        )
    path = resolve_checkpoint(checkpoint)
    try:
        policy = get_policy_class(name).from_pretrained(path).eval()
    except AgentError:
        raise
    except (ValueError, OSError, RuntimeError, KeyError, TypeError) as exc:  # read_weights' ValueError names the file
        raise CheckpointError(f"agent {name!r}: cannot load checkpoint {path}: {exc}") from exc
    policy.to(device)
    return LearnedAgent(name, policy, str(path), seed)


def agent_entries() -> dict[str, AgentEntry]:
    """name -> registry entry of every agent of the package (its description; each needs a checkpoint)."""
    return {
        name: AgentEntry(functools.partial(load_agent, name), config_cls.description, requires_checkpoint=True)
        for name, config_cls in available_agents().items()
    }
