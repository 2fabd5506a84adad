"""Agents by name: the built-ins and the plugins of the entry-point group `csot_bench.agents`.

A plugin is declared by the package that provides it, e.g. in its pyproject.toml:

    [project.entry-points."csot_bench.agents"]
    trirelvla = "trirelvla_agent.eval_agent:make_agent"

Each value is `"module:factory"` with `factory(checkpoint: str | None, **kwargs) -> Agent`. Plugins are looked up
by name and imported only when that name is asked for, so `list_agents()` imports nothing heavy.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import os
from typing import Any

from csot_bench.agents.base import Agent, check_agent

ENTRY_POINT_GROUP = "csot_bench.agents"

BUILTINS: dict[str, tuple[str, str]] = {
    "random": ("csot_bench.agents.random_agent:make_random_agent", "uniform random actions (lower bound)"),
    "scripted": (
        "csot_bench.agents.scripted:make_scripted_agent",
        "task experts on simulator state (privileged upper bound)",
    ),
}


class AgentError(ValueError):
    """An agent cannot be made (unknown name, missing checkpoint, bad plugin)."""


class UnknownAgentError(AgentError):
    pass


class MissingCheckpointError(AgentError):
    pass


def _plugin_entry_points() -> dict[str, Any]:
    """name -> entry point of every installed plugin (tests replace this function)."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _load(target: str):
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def list_agents() -> dict[str, str]:
    """name -> one-line description of every built-in and installed plugin agent."""
    agents = {name: desc for name, (_, desc) in BUILTINS.items()}
    for name, ep in sorted(_plugin_entry_points().items()):
        agents.setdefault(name, f"plugin {ep.value}")
    return agents


def make_agent(name: str, checkpoint: str | None = None, **kwargs: Any) -> Agent:
    """Build agent `name`; raises UnknownAgentError (listing the known ones) or MissingCheckpointError."""
    if name in BUILTINS:
        factory = _load(BUILTINS[name][0])
    else:
        plugins = _plugin_entry_points()
        if name not in plugins:
            known = ", ".join(sorted(list_agents()))
            raise UnknownAgentError(
                f"unknown agent {name!r}; known agents: {known} (plugins register under the "
                f"entry-point group {ENTRY_POINT_GROUP!r})"
            )
        try:
            factory = plugins[name].load()
        except Exception as exc:  # an uninstalled optional dependency (torch) is the common case
            raise AgentError(f"agent {name!r}: its plugin {plugins[name].value!r} failed to import: {exc!r}") from exc
    if checkpoint is not None and not os.path.exists(checkpoint):
        raise AgentError(f"agent {name!r}: checkpoint {checkpoint!r} does not exist")
    if checkpoint is None and getattr(factory, "requires_checkpoint", False):
        raise MissingCheckpointError(f"agent {name!r} needs weights: pass --checkpoint DIR (a trained checkpoint)")
    agent = factory(checkpoint, **kwargs)
    check_agent(agent)
    if checkpoint is None and getattr(agent, "requires_checkpoint", False):
        raise MissingCheckpointError(f"agent {name!r} needs weights: pass --checkpoint DIR (a trained checkpoint)")
    return agent
