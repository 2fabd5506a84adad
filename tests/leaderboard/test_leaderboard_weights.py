"""A learned agent's row names the weights it was measured with, and weights present here must match it."""

import pytest

from csot_bench.eval.runner import checkpoint_hash
from csot_bench.leaderboard.validate import SubmissionError, weights_check


def _row(agent, checkpoint, digest):
    return {"agent": agent, "checkpoint_hash": digest, "config": {"checkpoint": checkpoint}}


def test_learned_rows_must_name_weights_that_match(tmp_path):
    ckpt = tmp_path / "w"
    ckpt.mkdir()
    (ckpt / "model.safetensors").write_bytes(b"weights")
    (ckpt / "config.json").write_text("{}")
    good = checkpoint_hash(str(ckpt))
    weights_check(_row("random", None, None))  # not learned: nothing to name
    weights_check(_row("trirelvla", str(ckpt), good))
    weights_check(_row("trirelvla", "w", good), root=str(tmp_path))  # relative to the repository root
    weights_check(_row("trirelvla", str(tmp_path / "elsewhere"), good))  # not present here: not judged
    with pytest.raises(SubmissionError, match="names no weights"):
        weights_check(_row("trirelvla", str(ckpt), None))
    (ckpt / "config.json").write_text('{"n_action_steps": 2}')  # the config decides what the weights do
    with pytest.raises(SubmissionError, match="re-measure the row"):
        weights_check(_row("trirelvla", str(ckpt), good))
    (ckpt / "config.json").write_text("{}")
    weights_check(_row("trirelvla", str(ckpt), good))
    (ckpt / "model.safetensors").write_bytes(b"other weights")
    with pytest.raises(SubmissionError, match="re-measure the row"):
        weights_check(_row("trirelvla", str(ckpt), good))
