"""Exported fp16 weights: what ships with the package, and what csot-eval loads without --checkpoint."""

import numpy as np
import pytest
from safetensors.torch import load_file

from tests.agent.fixtures import observation
from trirelvla_agent import eval_agent
from trirelvla_agent.train.export import export


def test_export_halves_parameters_keeps_buffers_and_acts_the_same(make_policy, tmp_path):
    policy = make_policy().eval()
    policy.save_pretrained(tmp_path / "src")
    dst = export(tmp_path / "src", "trirelvla", tmp_path / "out")
    tensors = load_file(str(dst / "model.safetensors"))
    params = {n for n, _ in policy.named_parameters()}
    assert {str(tensors[k].dtype) for k in tensors if k in params} == {"torch.float16"}
    assert all(str(v.dtype) != "torch.float16" for k, v in tensors.items() if k not in params)
    assert (dst / "config.json").read_text() == (tmp_path / "src" / "config.json").read_text()
    agent = eval_agent.load_agent("trirelvla", str(dst))
    obs = observation()
    policy.reset()
    np.testing.assert_allclose(agent.act(obs), np.clip(policy.select_action(obs), -1, 1), atol=2e-2)


def test_shipped_weights_stand_in_for_the_checkpoint(make_policy, tmp_path, monkeypatch):
    with pytest.raises(eval_agent.MissingCheckpointError, match="--checkpoint"):
        monkeypatch.setattr(eval_agent, "WEIGHTS_DIR", tmp_path / "weights")
        eval_agent.load_agent("trirelvla", None)
    make_policy().save_pretrained(tmp_path / "src")
    export(tmp_path / "src", "trirelvla", tmp_path / "weights" / "trirelvla")
    assert eval_agent.agent_entries()["trirelvla"].requires_checkpoint is False
    agent = eval_agent.load_agent("trirelvla", None)
    assert agent.checkpoint == str(tmp_path / "weights" / "trirelvla") and agent.requires_checkpoint is False
    assert eval_agent.load_agent("trirelvla", str(tmp_path / "src")).checkpoint == str(tmp_path / "src")


def test_n_action_steps_is_an_inference_override(make_policy, tmp_path):
    make_policy().save_pretrained(tmp_path / "src")
    agent = eval_agent.load_agent("trirelvla", str(tmp_path / "src"), n_action_steps="4")
    assert agent.policy.config.n_action_steps == 4
    obs = observation()
    agent.reset()
    calls = []
    predict = agent.policy.predict_action_chunk
    agent.policy.predict_action_chunk = lambda *a, **k: calls.append(1) or predict(*a, **k)
    for _ in range(8):
        agent.act(obs)
    assert len(calls) == 2  # a new chunk every 4 actions
    with pytest.raises(ValueError, match="n_action_steps='9'"):
        eval_agent.load_agent("trirelvla", str(tmp_path / "src"), n_action_steps="9")


def test_export_can_set_the_replanning_interval(make_policy, tmp_path):
    make_policy().save_pretrained(tmp_path / "src")
    dst = export(tmp_path / "src", "trirelvla", tmp_path / "out", n_action_steps=4)
    assert eval_agent.load_agent("trirelvla", str(dst)).policy.config.n_action_steps == 4


def test_exported_bytes_do_not_depend_on_the_run(make_policy, tmp_path):
    make_policy().save_pretrained(tmp_path / "src")
    contents = {
        (export(tmp_path / "src", "trirelvla", tmp_path / f"out{i}") / "model.safetensors").read_bytes()
        for i in range(4)
    }
    assert len(contents) == 1  # the header's metadata has one entry: no map order to vary
