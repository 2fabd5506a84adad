"""Open-loop action error of checkpoints on demo windows, beside the mean action (the inference-path check)."""

import json
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from trirelvla_agent.data import DemoWindowDataset
from trirelvla_agent.train.cli import main as train
from trirelvla_agent.train.openloop import action_errors, main, openloop_row


def test_action_errors_of_known_actions():
    t = np.array([[0.1, -0.2, 0.3, 0.0, 0.0, 0.1, 1.0], [0.3, 0.2, -0.1, 0.1, 0.0, 0.0, -1.0]])
    assert action_errors(t, t) == {"pos_l1": 0.0, "rot_l1": 0.0, "gripper_agree": 1.0}
    flipped = t.copy()
    flipped[:, 6] *= -1
    flipped[:, :3] += 0.5
    e = action_errors(flipped, t)
    assert e["gripper_agree"] == 0.0 and e["pos_l1"] == pytest.approx(0.5) and e["rot_l1"] == 0.0


class _Oracle(torch.nn.Module):
    """Predicts each window's own demo chunk (optionally shifted by one step): the executed slice must line up."""

    def __init__(self, n_action_steps: int, shift: int = 0) -> None:
        super().__init__()
        self.config = SimpleNamespace(n_action_steps=n_action_steps)
        self.shift = shift

    def predict_action_chunk(self, batch):
        return torch.roll(torch.as_tensor(batch["actions"]), self.shift, dims=1)


def test_an_oracle_has_zero_error_and_a_shifted_one_does_not(demo_file):
    ds = DemoWindowDataset([demo_file], action_horizon=4)
    exact = openloop_row(_Oracle(4), ds)
    assert exact["pos_l1"] == 0.0 and exact["gripper_agree"] == 1.0 and exact["pos_l1_vs_mean_action"] == 0.0
    assert exact["mean_action_pos_l1"] > 0
    shifted = openloop_row(_Oracle(4, shift=1), ds)
    assert shifted["pos_l1"] > 0
    assert shifted["mean_action_pos_l1"] == exact["mean_action_pos_l1"]  # the same targets


def test_cli_reports_every_checkpoint(demo_file, tmp_path, capsys):
    out = tmp_path / "run"
    args = ["--data", demo_file, "--steps", "2", "--batch-size", "4", "--save-every", "1", "--output-dir", str(out)]
    assert train(args) == 0
    ckpts = [str(out / "train" / "step_1"), str(out / "train" / "final")]
    capsys.readouterr()
    assert main([*ckpts, "--agent", "trirelvla", "--data", demo_file, "--json", str(tmp_path / "o.json")]) == 0
    rows = json.loads((tmp_path / "o.json").read_text())
    assert [r["checkpoint"] for r in rows] == ckpts
    for r in rows:
        assert r["pos_l1_vs_mean_action"] == pytest.approx(r["pos_l1"] / r["mean_action_pos_l1"])
        assert 0.0 <= r["gripper_agree"] <= 1.0 and r["windows"] > 0
    assert "mean action" in capsys.readouterr().out


def test_a_folder_without_a_checkpoint_is_named(demo_file, tmp_path, capsys):
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--agent", "trirelvla", "--data", demo_file])
    assert "not a checkpoint folder" in capsys.readouterr().err
