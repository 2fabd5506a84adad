"""`csot-eval carry`: a run on an earlier list version seeds a run on the current one with the records of the lists
that did not change; the resumed run equals an uninterrupted run on the current lists."""

from __future__ import annotations

import json
import os
import shutil

import pytest
from eval_helpers import by_id, small_config

from csot_bench.episodes.lists import EPISODE_LIST_VERSION
from csot_bench.eval.carry import CARRIED_FILE, CarryError, carry_run
from csot_bench.eval.cli import main
from csot_bench.eval.runner import run_eval


def _older_run(whole_dir: str, dst: str, redrawn: str) -> None:
    """A copy of `whole_dir` as if it had run on an earlier list version in which `redrawn` held other episodes."""
    shutil.copytree(whole_dir, dst)
    path = os.path.join(dst, "config.json")
    with open(path) as f:
        cfg = json.load(f)
    cfg["episode_list_version"] = "v0"
    cfg["list_checksums"][redrawn] = "0" * 64
    with open(path, "w") as f:
        json.dump(cfg, f)


def test_carry_keeps_unchanged_lists_and_the_resume_plays_the_rest(tmp_path, whole_run, capsys):
    cfg, whole = whole_run
    src, out = str(tmp_path / "old"), str(tmp_path / "new")
    _older_run(cfg.out, src, "task_test_L2")
    assert main(["carry", src, "--out", out]) == 0
    assert "still to play: task_test_L2" in capsys.readouterr().out
    with open(os.path.join(out, CARRIED_FILE)) as f:
        note = json.load(f)
    assert note["lists_to_play"] == ["task_test_L2"]
    assert note["source_list_version"] == "v0" and note["list_version"] == EPISODE_LIST_VERSION
    carried = [json.loads(line) for line in open(os.path.join(out, "results.jsonl"))]
    assert {r["list"] for r in carried} == {"task_train", "task_test_L1", "task_test_L3"}
    assert len(carried) == len(whole) - 3  # 3 episodes of each of the four task lists
    resumed = run_eval(small_config(out))  # the old run's arguments, the new directory
    assert by_id(resumed) == by_id(whole)


def test_carry_refuses_what_it_cannot_use(tmp_path, whole_run):
    cfg, _ = whole_run
    with pytest.raises(CarryError, match="no config.json"):
        carry_run(str(tmp_path / "missing"), str(tmp_path / "a"))
    with pytest.raises(CarryError, match="already holds a run"):
        carry_run(cfg.out, cfg.out)
    bare = str(tmp_path / "bare")
    _older_run(cfg.out, bare, "task_train")
    with open(os.path.join(bare, "config.json")) as f:
        data = json.load(f)
    data["list_checksums"] = {}
    with open(os.path.join(bare, "config.json"), "w") as f:
        json.dump(data, f)
    with pytest.raises(CarryError, match="records no list checksums"):
        carry_run(bare, str(tmp_path / "b"))
    assert not os.path.exists(str(tmp_path / "b"))


def test_carry_cli_names_the_problem(tmp_path, capsys):
    assert main(["carry", str(tmp_path / "nowhere"), "--out", str(tmp_path / "x")]) == 2
    assert "no config.json" in capsys.readouterr().err
