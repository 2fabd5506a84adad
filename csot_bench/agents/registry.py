"""Agents by name: the built-ins and those of plugin packages (the entry-point group `csot_bench.agents`).

A package that provides agents declares ONE entry point in its pyproject.toml, e.g.

    [project.entry-points."csot_bench.agents"]
    trirelvla_agent = "trirelvla_agent.eval_agent:agent_entries"

whose value is a function returning `{agent name: AgentEntry(factory, description, requires_checkpoint)}` for
every agent of the package, with `factory(checkpoint: str | None, **kwargs) -> Agent` a callable or a
`"module:function"` string (imported only when that agent is made). Listing the agents calls each plugin's
function, so that module must be light (no torch): the heavy imports belong in the factories.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from csot_bench.agents.base import Agent, check_agent

ENTRY_POINT_GROUP = "csot_bench.agents"


@dataclass(frozen=True)
class AgentEntry:
    """One agent of the registry."""

    factory: str | Callable[..., Agent]
    """`factory(checkpoint, **kwargs) -> Agent`, or `"module:function"` naming it (imported when needed)."""
    description: str
    """One line shown by `csot-eval --list-agents`."""
    requires_checkpoint: bool = False
    """True: the agent cannot act without weights (`--checkpoint DIR`)."""
    learned: bool = False
    """True: the agent acts from learned weights (given with `--checkpoint`, or `weights`), so a leaderboard row of
    it must name the weights it was measured with."""
    weights: str | None = None
    """Folder of the weights the agent loads without `--checkpoint` (shipped with its package), or None."""

    def load_factory(self) -> Callable[..., Agent]:
        if callable(self.factory):
            return self.factory
        module, _, attr = self.factory.partition(":")
        return getattr(importlib.import_module(module), attr)


BUILTINS: dict[str, AgentEntry] = {
    "random": AgentEntry("csot_bench.agents.random_agent:make_random_agent", "uniform random actions (lower bound)"),
    "scripted": AgentEntry(
        "csot_bench.agents.scripted:make_scripted_agent", "task experts on simulator state (privileged upper bound)"
    ),
    "scripted-relation-blind": AgentEntry(
        "csot_bench.agents.blind:make_relation_blind_agent",
        "task experts on simulator state with a uniformly guessed relation (privileged chance baseline)",
    ),
    "scripted-instruction-blind": AgentEntry(
        "csot_bench.agents.blind:make_instruction_blind_agent",
        "task experts on simulator state playing a guessed task and relation the scene allows (privileged chance baseline)",
    ),
}


class AgentError(ValueError):
    """An agent cannot be made (unknown name, missing checkpoint, bad plugin)."""


class UnknownAgentError(AgentError):
    pass


class MissingCheckpointError(AgentError):
    pass


def _plugin_entry_points() -> dict[str, Any]:
    """plugin name -> entry point of every installed plugin package (tests replace this function)."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _plugin_agents() -> tuple[dict[str, AgentEntry], dict[str, str]]:
    """(agent name -> entry of every plugin that loads, plugin name -> why it did not load)."""
    agents: dict[str, AgentEntry] = {}
    failed: dict[str, str] = {}
    for plugin, ep in sorted(_plugin_entry_points().items()):
        try:
            entries = ep.load()()
            if not isinstance(entries, Mapping) or not all(isinstance(e, AgentEntry) for e in entries.values()):
                raise TypeError(f"returned {type(entries).__name__}, not a mapping of name -> AgentEntry")
        except Exception as exc:  # a plugin's broken install must not hide the other agents
            failed[plugin] = f"{ep.value!r} failed to import: {exc!r}"
            continue
        for name, entry in entries.items():
            agents.setdefault(name, entry)
    return agents, failed


def _all_agents() -> tuple[dict[str, AgentEntry], dict[str, str]]:
    plugins, failed = _plugin_agents()
    return {**plugins, **BUILTINS}, failed


def list_agents() -> dict[str, str]:
    """name -> one-line description of every built-in and plugin agent (a plugin that fails to import is listed
    under its own name, saying why)."""
    agents, failed = _all_agents()
    out = {name: entry.description for name, entry in sorted(agents.items())}
    for plugin, why in failed.items():
        out.setdefault(plugin, f"(plugin unavailable: {why})")
    return out


def make_agent(name: str, checkpoint: str | None = None, **kwargs: Any) -> Agent:
    """Build agent `name`; raises UnknownAgentError (listing the known ones), MissingCheckpointError, or an
    AgentError when its plugin or factory cannot be imported."""
    if name in BUILTINS:
        entry = BUILTINS[name]
    else:
        agents, failed = _all_agents()
        if name not in agents:
            known = ", ".join(sorted(agents))
            broken = "".join(f"; plugin {plugin!r} is unavailable: {why}" for plugin, why in failed.items())
            raise UnknownAgentError(
                f"unknown agent {name!r}; known agents: {known} (plugins register under the "
                f"entry-point group {ENTRY_POINT_GROUP!r}){broken}"
            )
        entry = agents[name]
    try:
        factory = entry.load_factory()
    except Exception as exc:  # an uninstalled optional dependency (torch) is the common case
        raise AgentError(f"agent {name!r}: its factory {entry.factory!r} failed to import: {exc!r}") from exc
    if checkpoint is not None and not os.path.exists(checkpoint):
        raise AgentError(f"agent {name!r}: checkpoint {checkpoint!r} does not exist")
    if checkpoint is None and entry.requires_checkpoint:
        raise MissingCheckpointError(f"agent {name!r} needs weights: pass --checkpoint DIR (a trained checkpoint)")
    try:
        agent = factory(checkpoint, **kwargs)
    except ImportError as exc:  # a factory that imports its dependencies (torch) when called
        raise AgentError(f"agent {name!r} cannot be made, a dependency failed to import: {exc!r}") from exc
    check_agent(agent)
    if checkpoint is None and getattr(agent, "requires_checkpoint", False):
        raise MissingCheckpointError(f"agent {name!r} needs weights: pass --checkpoint DIR (a trained checkpoint)")
    return agent
