"""Agent registry: built-ins, plugins through the entry-point group (a fake one), clear errors."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
import types

import numpy as np
import pytest

from csot_bench.agents import (
    Agent,
    AgentEntry,
    AgentError,
    MissingCheckpointError,
    UnknownAgentError,
    list_agents,
    make_agent,
    registry,
)


class FakeLearned(Agent):
    name, obs_mode, requires_checkpoint = "fake", "rgb", True

    def __init__(self, checkpoint):
        super().__init__()
        self.checkpoint = checkpoint

    def act(self, obs):
        return np.zeros(7, np.float32)


def fake_factory(checkpoint, **kwargs):
    return FakeLearned(checkpoint)


def fake_agents():
    """The plugin's one entry point: every agent it provides."""
    return {"fake": AgentEntry("fake_csot_plugin:fake_factory", "a fake learned agent", requires_checkpoint=True)}


def _install(monkeypatch, *eps):
    real = importlib.metadata.entry_points

    def entry_points(**kw):
        if kw.get("group") == registry.ENTRY_POINT_GROUP:
            return importlib.metadata.EntryPoints(eps)
        return real(**kw)

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)


@pytest.fixture
def fake_plugin(monkeypatch):
    """Install module `fake_csot_plugin` and the entry point `fake_plugin = fake_csot_plugin:fake_agents`."""
    mod = types.ModuleType("fake_csot_plugin")
    mod.fake_factory, mod.fake_agents = fake_factory, fake_agents
    monkeypatch.setitem(sys.modules, "fake_csot_plugin", mod)
    ep = importlib.metadata.EntryPoint("fake_plugin", "fake_csot_plugin:fake_agents", registry.ENTRY_POINT_GROUP)
    _install(monkeypatch, ep)
    return ep


def test_builtins_listed_and_made():
    agents = list_agents()
    assert {"random", "scripted"} <= set(agents) and all(agents.values())
    r, s = make_agent("random"), make_agent("scripted")
    assert (r.privileged, r.obs_mode, s.privileged, s.obs_mode) == (False, "state", True, "state")
    r.seed([1, 2])
    a = r.act(None)
    r.seed([1, 2])
    assert a.shape == (7,) and np.abs(a).max() <= 1 and np.array_equal(a, r.act(None))


def test_unknown_agent_lists_known_ones():
    with pytest.raises(UnknownAgentError, match="unknown agent 'nope'.*random.*scripted"):
        make_agent("nope")


def test_plugin_loaded_by_name_and_checkpoint_required(fake_plugin, tmp_path):
    assert list_agents()["fake"] == "a fake learned agent"
    with pytest.raises(MissingCheckpointError, match="'fake' needs weights: pass --checkpoint"):
        make_agent("fake")
    with pytest.raises(ValueError, match="does not exist"):
        make_agent("fake", str(tmp_path / "missing"))
    agent = make_agent("fake", str(tmp_path))
    assert isinstance(agent, FakeLearned) and agent.checkpoint == str(tmp_path)


def test_cli_says_when_weights_are_missing(fake_plugin, tmp_path, capsys):
    from csot_bench.eval.cli import main

    assert main(["--agent", "fake", "--out", str(tmp_path), "--no-progress"]) == 2
    assert "needs weights: pass --checkpoint DIR" in capsys.readouterr().err
    assert main(["--agent", "nope", "--out", str(tmp_path)]) == 2
    assert "known agents: fake, random, scripted" in capsys.readouterr().err


def test_plugin_failing_to_import_is_a_clean_agent_error(monkeypatch):
    broken = importlib.metadata.EntryPoint("broken", "no_such_plugin_module:agents", registry.ENTRY_POINT_GROUP)
    _install(monkeypatch, broken)
    assert "no_such_plugin_module" in list_agents()["broken"] and "random" in list_agents()
    with pytest.raises(AgentError, match="no_such_plugin_module"):
        make_agent("broken")
    assert make_agent("random").name == "random"  # the built-ins still work
    mod = types.ModuleType("fake_csot_plugin")
    mod.fake_agents = lambda: {"fake": AgentEntry("no_such_factory_module:make", "factory fails to import")}
    monkeypatch.setitem(sys.modules, "fake_csot_plugin", mod)
    _install(
        monkeypatch, importlib.metadata.EntryPoint("p", "fake_csot_plugin:fake_agents", registry.ENTRY_POINT_GROUP)
    )
    with pytest.raises(AgentError, match="no_such_factory_module"):
        make_agent("fake")


def test_csot_bench_never_imports_torch_or_the_agent_package():
    """Nothing of csot_bench imports torch; the agent package is imported only to list its agents (its light
    configuration modules), never torch."""
    code = (
        "import sys, csot_bench.eval.cli, csot_bench.leaderboard.cli, csot_bench.agents as a; "
        "a.make_agent('random'); "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('torch', 'trirelvla_agent')]; "
        "assert not bad, bad; "
        "a.list_agents(); "
        "bad = [m for m in sys.modules if m.split('.')[0] == 'torch']; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
