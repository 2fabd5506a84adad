"""Agent registry: a name maps to a config class, and the policy class is found by naming convention.

An agent lives in `trirelvla_agent/policies/<name>/` with `configuration_<name>.py` defining `XConfig` and
calling `register_agent(name, XConfig, description)`, and `modeling_<name>.py` defining `XPolicy`. Adding an
agent adds a folder; nothing central changes (the policies package is scanned on first use).
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass
from typing import Any

_AGENTS: dict[str, AgentSpec] = {}
_DISCOVERED = False


@dataclass(frozen=True)
class AgentSpec:
    """One registered agent."""

    name: str
    """Name used on the command line (`--agent NAME`)."""
    config_cls: type
    """Its configuration dataclass, `XConfig`."""
    description: str
    """One line shown by `csot-train --list-agents`."""

    @property
    def policy_cls(self) -> type:
        """`XPolicy` from the sibling `modeling_*` module of the config's `configuration_*` module."""
        cfg_module = self.config_cls.__module__
        package, _, leaf = cfg_module.rpartition(".")
        if not leaf.startswith("configuration_") or not self.config_cls.__name__.endswith("Config"):
            raise TypeError(
                f"{self.config_cls.__qualname__} in {cfg_module} breaks the naming convention "
                "configuration_<name>.py: XConfig -> modeling_<name>.py: XPolicy"
            )
        module = importlib.import_module(f"{package}.modeling_{leaf[len('configuration_') :]}")
        policy_name = self.config_cls.__name__[: -len("Config")] + "Policy"
        try:
            return getattr(module, policy_name)
        except AttributeError as exc:
            raise TypeError(f"{module.__name__} defines no {policy_name}") from exc


def register_agent(name: str, config_cls: type, description: str) -> None:
    """Register an agent; registering the same name with another class is an error."""
    old = _AGENTS.get(name)
    if old is not None and old.config_cls is not config_cls:
        raise ValueError(f"agent {name!r} is already registered with {old.config_cls.__qualname__}")
    _AGENTS[name] = AgentSpec(name, config_cls, description)


def _discover() -> None:
    global _DISCOVERED
    if _DISCOVERED:
        return
    _DISCOVERED = True
    import trirelvla_agent.policies as policies

    for info in pkgutil.iter_modules(policies.__path__):
        if info.ispkg:
            importlib.import_module(f"{policies.__name__}.{info.name}.configuration_{info.name}")


def available_agents() -> dict[str, AgentSpec]:
    """All registered agents, by name."""
    _discover()
    return dict(sorted(_AGENTS.items()))


def get_agent(name: str) -> AgentSpec:
    """The agent registered as `name`; a ValueError lists the known names otherwise."""
    agents = available_agents()
    if name not in agents:
        raise ValueError(f"unknown agent {name!r}; registered: {sorted(agents)}")
    return agents[name]


def make_config(name: str, preset: str = "tiny", **overrides: Any) -> Any:
    """The agent's config for a preset (its `from_preset` when it has one)."""
    cls = get_agent(name).config_cls
    if hasattr(cls, "from_preset"):
        return cls.from_preset(preset, **overrides)
    return cls(**overrides)
