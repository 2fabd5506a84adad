"""`csot-train --agent NAME` end to end on a two-step configuration for every image baseline, then the
checkpoint through its csot-eval factory; `--list-agents` lists every agent with a description."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.agent.fixtures import observation
from tests.baselines.conftest import IMAGE_AGENTS, MICRO, RL_AGENTS
from trirelvla_agent.eval_agent import load_agent
from trirelvla_agent.train.cli import main


def test_list_agents_lists_every_agent(capsys):
    assert main(["--list-agents"]) == 0
    lines = dict(line.split(maxsplit=1) for line in capsys.readouterr().out.splitlines())
    assert {"trirelvla", *IMAGE_AGENTS, *RL_AGENTS} <= set(lines)
    assert all(len(desc) > 20 for desc in lines.values())


@pytest.mark.parametrize("name", IMAGE_AGENTS)
def test_csot_train_two_steps_then_eval(name, demo_file, tmp_path):
    sets = [f"{k}={json.dumps(list(v) if isinstance(v, tuple) else v)}" for k, v in MICRO[name].items()]
    out = tmp_path / "run"
    args = ["--agent", name, "--data", demo_file, "--steps", "2", "--batch-size", "2", "--log-every", "1"]
    assert main([*args, "--output-dir", str(out), "--set", *sets]) == 0
    final = out / "train" / "final"
    assert (final / "model.safetensors").is_file() and (final / "trainer_state.json").is_file()
    rows = [json.loads(x) for x in (out / "train" / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [1, 2] and all(np.isfinite(r["loss"]) for r in rows)
    assert not list(out.rglob("*.pt")) and not list(out.rglob("*.bin")) and not list(out.rglob("*.pkl"))
    agent = load_agent(name, str(out))
    agent.reset()
    a = agent.act(observation())
    assert a.shape == (7,) and a.dtype == np.float32 and np.abs(a).max() <= 1.0
