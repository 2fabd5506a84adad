"""Held-out loss per checkpoint of a run (the learning-curve tool)."""

import json

from trirelvla_agent.train.cli import main as train
from trirelvla_agent.train.heldout import checkpoints, main


def test_every_checkpoint_gets_a_heldout_loss(demo_file, tmp_path, capsys):
    out = tmp_path / "run"
    args = ["--data", demo_file, "--steps", "2", "--batch-size", "4", "--save-every", "1", "--output-dir", str(out)]
    assert train(args) == 0
    assert [s for s, _ in checkpoints(out)] == [1, 2]
    capsys.readouterr()
    assert main([str(out), "--agent", "trirelvla", "--data", demo_file, "--json", str(tmp_path / "h.json")]) == 0
    rows = json.loads((tmp_path / "h.json").read_text())
    assert [r["step"] for r in rows] == [1, 2]
    assert all(r["loss"] > 0 and "loss_act" in r for r in rows)
    assert rows[0]["loss"] != rows[1]["loss"]  # different weights, same windows and noise
    assert "step      2" in capsys.readouterr().out
