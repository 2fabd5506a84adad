"""Every agent of `trirelvla_agent.policies` as a `csot_bench.agents.Agent`, for `csot-eval --agent NAME`.

`agent_entries()` is the package's one entry point of the group `csot_bench.agents`:

    [project.entry-points."csot_bench.agents"]
    trirelvla_agent = "trirelvla_agent.eval_agent:agent_entries"

It lists the policy folders (their configurations only, no torch) and gives each agent the one generic factory
`load_agent(name, checkpoint, seed=0, device="cpu")`: the policy class's `from_pretrained`, behind `LearnedAgent`,
whose `reset()` clears the policy's queues and `act(obs)` calls `select_action(obs)` and returns a (7,) float32
array clipped to [-1, 1]. `obs_mode` and `privileged` are the policy class's. `checkpoint` may be a checkpoint
folder (with `config.json`) or a `csot-train` output folder, whose last stage's `final/` is used. Without one,
an agent whose weights ship with the package (`trirelvla_agent/weights/<agent>/`, the weights its leaderboard
row was measured with) loads those; the others need `--checkpoint`.

One error path for every agent: a checkpoint that is missing a file, truncated or corrupt (unreadable
safetensors, a `config.json` that does not parse, weights that do not fit the configuration) raises
`CheckpointError`, the registry's `AgentError`, whose message names the file or folder; csot-eval prints it as
one line and exits 2.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

import numpy as np

from csot_bench.agents.base import Agent
from csot_bench.agents.registry import AgentEntry, AgentError, MissingCheckpointError
from trirelvla_agent.policies.factory import available_agents, get_policy_class


class CheckpointError(AgentError):
    """An agent's checkpoint cannot be loaded (missing file, truncated, corrupt, not matching its config)."""


WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
"""Weights shipped with the package, one checkpoint folder per agent name."""


def shipped_weights(name: str) -> Path | None:
    """The checkpoint folder shipped for agent `name`, or None."""
    folder = WEIGHTS_DIR / name
    return folder if (folder / "config.json").is_file() else None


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
    name: str,
    checkpoint: str | None = None,
    seed: int = 0,
    device: str = "cpu",
    n_action_steps: int | str | None = None,
    **kwargs: Any,
) -> LearnedAgent:
    """Agent `name` loaded from `checkpoint` (the shipped weights, or a MissingCheckpointError, without one).

    `n_action_steps` (`csot-eval --agent-arg n_action_steps=4`) overrides how many actions of each predicted chunk
    run before the next prediction, for chunking policies; it is an inference setting, the weights are the same.
    """
    if kwargs:
        raise ValueError(f"agent {name!r} takes only seed, device and n_action_steps, got {sorted(kwargs)}")
    if checkpoint is None:
        shipped = shipped_weights(name)
        if shipped is None:
            raise MissingCheckpointError(
                f"agent {name!r} needs weights: pass --checkpoint DIR (train one with csot-train --agent {name})"
            )
        checkpoint = shipped
    path = resolve_checkpoint(checkpoint)
    uses_shipped = path == shipped_weights(name)
    try:
        policy = get_policy_class(name).from_pretrained(path).eval()
    except AgentError:
        raise
    except (ValueError, OSError, RuntimeError, KeyError, TypeError) as exc:  # read_weights' ValueError names the file
        raise CheckpointError(f"agent {name!r}: cannot load checkpoint {path}: {exc}") from exc
    if n_action_steps is not None:
        if not hasattr(policy.config, "n_action_steps"):
            raise ValueError(f"agent {name!r} does not execute action chunks: n_action_steps does not apply")
        try:
            policy.config = dataclasses.replace(policy.config, n_action_steps=int(n_action_steps))
        except ValueError as exc:
            raise ValueError(f"agent {name!r}: n_action_steps={n_action_steps!r}: {exc}") from exc
    policy.to(device)
    agent = LearnedAgent(name, policy, str(path), seed)
    if uses_shipped:
        agent.requires_checkpoint = False  # the package's weights stand in for --checkpoint
    return agent


def agent_entries() -> dict[str, AgentEntry]:
    """name -> registry entry of every agent of the package (its description; each needs a checkpoint)."""
    return {
        name: AgentEntry(
            functools.partial(load_agent, name),
            config_cls.description,
            requires_checkpoint=shipped_weights(name) is None,
            learned=True,
            weights=None if shipped_weights(name) is None else str(shipped_weights(name)),
        )
        for name, config_cls in available_agents().items()
    }
