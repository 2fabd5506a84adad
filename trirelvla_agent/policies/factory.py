"""Policies by agent name: every folder of `trirelvla_agent/policies/` that holds a configuration is an agent.

A folder `policies/<folder>/` with `configuration_<folder>.py` defining one `PolicyConfig` subclass `XConfig`
(with its `agent_name` and `description`) and `modeling_<folder>.py` defining `XPolicy` (a `PreTrainedPolicy`
with `config_class = XConfig`) is found by that naming; adding the folder is all it takes, for `csot-train`
and, through `trirelvla_agent.eval_agent.agent_entries` (the package's entry point of the group
`csot_bench.agents`), for `csot-eval`. Listing imports the configuration modules only, which never import torch;
a policy's modeling module is imported when its class is asked for.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import inspect
import pkgutil
from typing import TYPE_CHECKING, Any

from trirelvla_agent.policies.common.configuration import PolicyConfig

if TYPE_CHECKING:
    from trirelvla_agent.policies.common.pretrained import PreTrainedPolicy

_POLICIES = "trirelvla_agent.policies"


@functools.cache
def _discover() -> dict[str, type[PolicyConfig]]:
    policies = importlib.import_module(_POLICIES)
    found: dict[str, type[PolicyConfig]] = {}
    for info in sorted(pkgutil.iter_modules(policies.__path__), key=lambda i: i.name):
        module_name = f"{_POLICIES}.{info.name}.configuration_{info.name}"
        if not info.ispkg or importlib.util.find_spec(module_name) is None:
            continue  # not an agent folder (e.g. `common`)
        module = importlib.import_module(module_name)
        configs = [
            c
            for c in vars(module).values()
            if inspect.isclass(c) and issubclass(c, PolicyConfig) and c.__module__ == module_name
        ]
        if len(configs) != 1 or not configs[0].__name__.endswith("Config"):
            raise TypeError(f"{module_name} must define exactly one PolicyConfig subclass XConfig, found {configs}")
        cls = configs[0]
        for attr in ("agent_name", "description"):
            if not isinstance(getattr(cls, attr, None), str):
                raise TypeError(f"{cls.__qualname__} in {module_name} declares no {attr}")
        if cls.agent_name in found:
            raise TypeError(
                f"agent {cls.agent_name!r} is declared twice: by {found[cls.agent_name].__module__} and {module_name}"
            )
        found[cls.agent_name] = cls
    return dict(sorted(found.items()))


def available_agents() -> dict[str, type[PolicyConfig]]:
    """Agent name -> configuration class, of every policy folder."""
    return dict(_discover())


def get_config_class(name: str) -> type[PolicyConfig]:
    """The configuration class of agent `name`; a ValueError lists the known names otherwise."""
    agents = _discover()
    if name not in agents:
        raise ValueError(f"unknown agent {name!r}; registered: {sorted(agents)}")
    return agents[name]


def get_policy_class(name: str) -> type[PreTrainedPolicy]:
    """`XPolicy` of `modeling_<folder>.py`, beside the `configuration_<folder>.py` that defines `XConfig`."""
    from trirelvla_agent.policies.common.pretrained import PreTrainedPolicy

    config_cls = get_config_class(name)
    package, _, leaf = config_cls.__module__.rpartition(".")
    module = importlib.import_module(f"{package}.modeling_{leaf.removeprefix('configuration_')}")
    policy_name = config_cls.__name__.removesuffix("Config") + "Policy"
    policy_cls = getattr(module, policy_name, None)
    if not (inspect.isclass(policy_cls) and issubclass(policy_cls, PreTrainedPolicy)):
        raise TypeError(f"{module.__name__} defines no PreTrainedPolicy {policy_name} (agent {name!r})")
    if policy_cls.config_class is not config_cls:
        raise TypeError(f"{policy_name}.config_class is {policy_cls.config_class.__name__}, not {config_cls.__name__}")
    return policy_cls


def make_policy_config(name: str, preset: str = "tiny", **overrides: Any) -> PolicyConfig:
    """The configuration of agent `name` for `preset`, with field overrides."""
    return get_config_class(name).from_preset(preset, **overrides)


def make_policy(config: PolicyConfig, **kwargs: Any) -> PreTrainedPolicy:
    """A new policy of `config`'s agent (`kwargs` go to its constructor, e.g. `tokenizer`)."""
    return get_policy_class(config.agent_name)(config, **kwargs)
