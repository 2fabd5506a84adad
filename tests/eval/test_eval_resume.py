"""Resume: a kill -9 of a real csot-eval run, then the same command, gives exactly the uninterrupted results."""

from __future__ import annotations

import json
import os
import signal
import time

import pytest
from eval_helpers import by_id, csot_eval, marked_pids, small_config

from csot_bench.eval.results import read_results
from csot_bench.eval.runner import ConfigMismatchError, run_eval


def test_torn_last_line_is_dropped_and_cut(tmp_path):
    path = tmp_path / "results.jsonl"
    good = [json.dumps({"id": f"x/{i}", "success": True}) for i in range(3)]
    path.write_text("\n".join(good) + "\n" + '{"id": "x/3", "succ')
    recs = read_results(str(path), repair=True)
    assert [r["id"] for r in recs] == ["x/0", "x/1", "x/2"]
    assert path.read_text() == "\n".join(good) + "\n"
    path.write_text(good[0] + "\n" + "garbage\n" + good[1] + "\n")
    with pytest.raises(ValueError, match="line 2 is not valid JSON"):
        read_results(str(path))


def test_resume_with_another_config_is_refused(tmp_path, whole_run):
    cfg = small_config(str(tmp_path), episodes=1)
    run_eval(cfg)
    with pytest.raises(ConfigMismatchError, match=r"seed: 3 \(existing\) != 4 \(now\)"):
        run_eval(small_config(str(tmp_path), episodes=1, seed=4))
    # runtime knobs may change
    assert (
        len(run_eval(small_config(str(tmp_path), episodes=1, num_envs=2))) == 4
    )  # first episode of each of the 4 lists


def test_kill_and_resume_equals_uninterrupted(tmp_path, whole_run):
    cfg, whole = whole_run
    out = str(tmp_path / "killed")
    args = [
        "--agent",
        "random",
        "--suite",
        "task",
        "--split",
        "all",
        "--episodes",
        "3",
        "--seed",
        "3",
        "--num-envs",
        "2",
        "--out",
        out,
        "--no-progress",
        "--no-plots",
    ]
    mark = str(tmp_path)
    proc = csot_eval(args, mark)
    results = os.path.join(out, "results.jsonl")
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None:
        if os.path.exists(results) and len(read_results(results)) >= 2:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed: " + proc.stdout.read()
    os.kill(proc.pid, signal.SIGKILL)  # the parent only: its workers must notice and exit by themselves
    proc.wait()
    deadline = time.time() + 30
    while marked_pids(mark) and time.time() < deadline:
        time.sleep(0.2)
    assert not marked_pids(mark), "worker processes outlived the killed csot-eval"
    partial = read_results(results)
    assert 2 <= len(partial) < len(whole)
    resumed = csot_eval(args)
    out_text, _ = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, out_text
    assert f"{len(partial)} already done" in out_text
    final = read_results(results)
    assert len(final) == len({r["id"] for r in final}) == len(whole)  # none lost, none duplicated
    assert by_id(final) == by_id(whole)
