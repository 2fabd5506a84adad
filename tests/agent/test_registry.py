import sys
import textwrap

import pytest

import trirelvla_agent.policies as policies
from trirelvla_agent.eval_agent import agent_entries
from trirelvla_agent.policies import factory
from trirelvla_agent.policies.trirelvla import TriRelVLAConfig
from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy


def test_trirelvla_is_registered_and_found_by_naming_convention():
    assert factory.get_config_class("trirelvla") is TriRelVLAConfig
    assert factory.get_policy_class("trirelvla") is TriRelVLAPolicy
    assert "TriRelVLA" in TriRelVLAConfig.description


def test_unknown_agent_lists_known_ones():
    with pytest.raises(ValueError, match="trirelvla"):
        factory.get_config_class("nope")


CONFIGURATION = """
from dataclasses import dataclass
from typing import ClassVar

from trirelvla_agent.policies.common.configuration import PolicyConfig


@dataclass
class DummyConfig(PolicyConfig):
    agent_name: ClassVar[str] = "{name}"
    description: ClassVar[str] = "a test agent"

    x: int = 1
"""
MODELING = """
from trirelvla_agent.policies.common.pretrained import PreTrainedPolicy
from trirelvla_agent.policies.{folder}.configuration_{folder} import DummyConfig


class DummyPolicy(PreTrainedPolicy):
    config_class = DummyConfig

    def reset(self):
        pass

    def select_action(self, obs):
        return None
"""


@pytest.fixture
def policy_folders(tmp_path, monkeypatch):
    """Write agent folders into an extra directory of the policies package; the factory rescans."""
    monkeypatch.setattr(policies, "__path__", [*policies.__path__, str(tmp_path)])
    written = []

    def write(folder: str, name: str) -> None:
        d = tmp_path / folder
        d.mkdir()
        (d / "__init__.py").write_text("")
        (d / f"configuration_{folder}.py").write_text(textwrap.dedent(CONFIGURATION.format(name=name)))
        (d / f"modeling_{folder}.py").write_text(textwrap.dedent(MODELING.format(folder=folder)))
        written.append(folder)
        factory._discover.cache_clear()

    yield write
    for folder in written:
        for mod in [m for m in sys.modules if m.startswith(f"trirelvla_agent.policies.{folder}")]:
            del sys.modules[mod]
    factory._discover.cache_clear()


def test_a_new_agent_needs_only_its_own_modules(policy_folders):
    policy_folders("dummy", "dummy")
    assert factory.get_policy_class("dummy").__name__ == "DummyPolicy"
    assert factory.make_policy_config("dummy", x=3).x == 3
    assert agent_entries()["dummy"].description == "a test agent"  # csot-eval sees it too
    policy_folders("clash", "trirelvla")
    with pytest.raises(TypeError, match="declared twice"):
        factory.available_agents()
