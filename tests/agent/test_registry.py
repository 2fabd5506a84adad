import sys
import types
from dataclasses import dataclass

import pytest

from trirelvla_agent import registry
from trirelvla_agent.policies.trirelvla import TriRelVLAConfig
from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy


def test_trirelvla_is_registered_and_found_by_naming_convention():
    spec = registry.get_agent("trirelvla")
    assert spec.config_cls is TriRelVLAConfig
    assert spec.policy_cls is TriRelVLAPolicy
    assert "TriRelVLA" in spec.description


def test_unknown_agent_lists_known_ones():
    with pytest.raises(ValueError, match="trirelvla"):
        registry.get_agent("nope")


def test_a_new_agent_needs_only_its_own_modules(monkeypatch):
    cfg_mod = types.ModuleType("fake_agents.dummy.configuration_dummy")
    model_mod = types.ModuleType("fake_agents.dummy.modeling_dummy")

    @dataclass
    class DummyConfig:
        x: int = 1

    class DummyPolicy:
        pass

    DummyConfig.__module__ = cfg_mod.__name__
    cfg_mod.DummyConfig, model_mod.DummyPolicy = DummyConfig, DummyPolicy
    monkeypatch.setitem(sys.modules, cfg_mod.__name__, cfg_mod)
    monkeypatch.setitem(sys.modules, model_mod.__name__, model_mod)
    monkeypatch.setattr(registry, "_AGENTS", dict(registry._AGENTS))
    registry.register_agent("dummy", DummyConfig, "a test agent")
    assert registry.get_agent("dummy").policy_cls is DummyPolicy
    assert registry.make_config("dummy", x=3).x == 3
    with pytest.raises(ValueError, match="already registered"):
        registry.register_agent("dummy", TriRelVLAConfig, "clash")
