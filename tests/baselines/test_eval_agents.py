"""`trirelvla_agent.eval_agent`: every learned agent as a csot-eval `Agent`, directly, through the package's
installed entry point, and through the plugin registry of `csot_bench.agents` (entry points faked)."""

from __future__ import annotations

import importlib.metadata

import numpy as np
import pytest
import torch

from csot_bench.agents import MissingCheckpointError, make_agent, registry
from tests.agent.fixtures import observation
from tests.baselines.conftest import IMAGE_AGENTS, RL_AGENTS
from trirelvla_agent import eval_agent
from trirelvla_agent.eval_agent import agent_entries, load_agent, shipped_weights
from trirelvla_agent.policies.factory import available_agents

ENTRY_POINT = "trirelvla_agent.eval_agent:agent_entries"
"""The package's one entry point of the group `csot_bench.agents` (pyproject.toml)."""


def test_a_factory_for_every_learned_agent():
    entries = agent_entries()
    assert set(entries) == set(available_agents()) == {"trirelvla", *IMAGE_AGENTS, *RL_AGENTS}
    for name, entry in entries.items():
        shipped = shipped_weights(name)
        assert entry.requires_checkpoint is (shipped is None)
        if shipped is None:
            with pytest.raises(MissingCheckpointError, match="--checkpoint"):
                entry.load_factory()(None)
        else:  # the weights that ship with the package stand in for --checkpoint
            agent = entry.load_factory()(None)
            assert agent.checkpoint == str(shipped) and agent.requires_checkpoint is False
    installed = {ep.value: ep for ep in importlib.metadata.entry_points(group=registry.ENTRY_POINT_GROUP)}
    assert installed[ENTRY_POINT].load() is agent_entries  # "trirelvla_agent.eval_agent:agent_entries" resolves


@pytest.mark.parametrize("name", IMAGE_AGENTS)
def test_image_agent_acts_like_its_policy(name, make_policy, tmp_path):
    policy, _ = make_policy(name)
    policy.eval().save_pretrained(tmp_path / "ckpt")
    agent = load_agent(name, str(tmp_path / "ckpt"))
    want = (name, type(policy).obs_mode, False, True)
    assert (agent.name, agent.obs_mode, agent.privileged, agent.requires_checkpoint) == want
    obs = observation()
    policy.reset()
    agent.reset()
    for _ in range(policy.config.n_action_steps + 1):
        a = agent.act(obs)
        assert a.shape == (7,) and a.dtype == np.float32 and np.abs(a).max() <= 1.0
        np.testing.assert_array_equal(a, policy.select_action(obs))


def test_trirelvla_agent_needs_depth(tmp_path, tokenizer):
    from trirelvla_agent.policies.trirelvla import TriRelVLAConfig
    from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy

    torch.manual_seed(0)
    TriRelVLAPolicy(TriRelVLAConfig.from_preset("tiny"), tokenizer=tokenizer).save_pretrained(tmp_path / "t")
    agent = load_agent("trirelvla", str(tmp_path / "t"))
    assert (agent.obs_mode, agent.privileged) == ("rgbd", False)
    a = agent.act(observation())
    assert a.shape == (7,) and np.abs(a).max() <= 1.0


def test_through_the_plugin_registry(monkeypatch, make_policy, tmp_path):
    eps = [importlib.metadata.EntryPoint("trirelvla_agent", ENTRY_POINT, registry.ENTRY_POINT_GROUP)]
    monkeypatch.setattr(registry, "_plugin_entry_points", lambda: {ep.name: ep for ep in eps})
    assert set(agent_entries()) <= set(registry.list_agents())
    with monkeypatch.context() as m:
        m.setattr(eval_agent, "WEIGHTS_DIR", tmp_path / "none")  # as if the package shipped no weights
        with pytest.raises(MissingCheckpointError):
            make_agent("cogvla")
    policy, _ = make_policy("cogvla")
    policy.save_pretrained(tmp_path / "c")
    agent = make_agent("cogvla", str(tmp_path / "c"))
    assert agent.act(observation()).shape == (7,)


def test_not_a_checkpoint(tmp_path):
    with pytest.raises(MissingCheckpointError, match="neither"):
        load_agent("octo", str(tmp_path))
