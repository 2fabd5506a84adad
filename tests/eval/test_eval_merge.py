"""Sharding: `--shard i/n` runs merged with `csot-eval merge` equal the unsharded run exactly."""

from __future__ import annotations

import dataclasses
import json
import os

import pytest
from eval_helpers import by_id, small_config

from csot_bench.eval.cli import main
from csot_bench.eval.merge import MergeError, merge_runs
from csot_bench.eval.runner import run_eval
from csot_bench.eval.selection import select_episodes


def test_shards_partition_the_selection():
    whole = [r.id for r in select_episodes("all", "all", 3)]
    shards = [[r.id for r in select_episodes("all", "all", 3, (i, 3))] for i in range(3)]
    assert sorted(sum(shards, [])) == sorted(whole) and len(set(sum(shards, []))) == len(whole)


def test_merged_shards_equal_the_whole(tmp_path, whole_run, capsys):
    cfg, whole = whole_run
    dirs = []
    for i in range(3):
        d = str(tmp_path / f"shard{i}")
        run_eval(small_config(d, shard=(i, 3)))
        dirs.append(d)
    out = str(tmp_path / "merged")
    sub = str(tmp_path / "sub.json")
    assert main(["merge", *dirs, "--out", out, "--no-plots", "--submit", sub]) == 0
    merged = [json.loads(line) for line in open(os.path.join(out, "results.jsonl"))]
    assert by_id(merged) == by_id(whole)
    assert [r["id"] for r in merged] == [r["id"] for r in whole]  # selection order
    with open(os.path.join(out, "summary.json")) as f:
        s_merged = json.load(f)
    whole_dir = str(tmp_path / "whole_summary")
    from csot_bench.eval.summary import summarize, to_jsonable, write_summary

    write_summary(summarize(whole), whole_dir, plots=False)
    with open(os.path.join(whole_dir, "summary.json")) as f:
        assert json.load(f) == s_merged == json.loads(json.dumps(to_jsonable(summarize(merged))))
    from csot_bench.leaderboard.validate import validate_file

    assert validate_file(sub)["total"]["episodes"] == len(whole)


def test_merge_refuses_overlap_and_other_configs(tmp_path):
    a, b, c = (str(tmp_path / x) for x in "abc")
    run_eval(small_config(a, episodes=1, shard=(0, 2)))
    run_eval(small_config(c, episodes=1, shard=(1, 2), seed=9))
    with pytest.raises(MergeError, match="overlapping shards"):
        merge_runs([a, a], str(tmp_path / "m1"))
    with pytest.raises(MergeError, match=r"seed: 3 \(existing\) != 9 \(now\)"):
        merge_runs([a, c], str(tmp_path / "m2"))
    # a record that belongs to another shard
    run_eval(small_config(b, episodes=1, shard=(1, 2)))
    with open(os.path.join(a, "results.jsonl")) as f:
        foreign = f.readline()
    with open(os.path.join(b, "results.jsonl"), "a") as f:
        f.write(foreign)
    with pytest.raises(MergeError, match="does not belong to shard 1/2"):
        merge_runs([a, b], str(tmp_path / "m3"))


def test_submission_needs_the_whole_run(whole_run):
    from csot_bench.eval.submit import build_submission

    cfg, whole = whole_run
    with pytest.raises(ValueError, match="merge the shards first"):
        build_submission(dataclasses.replace(cfg, shard=(0, 2)), whole)
