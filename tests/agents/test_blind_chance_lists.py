"""`python -m csot_bench.audit.blind_chance`: a blind baseline's run against its chance on the lists it played, the
chance's diagonal taken from the scripted agent's run on the same episodes."""

from __future__ import annotations

import json
import os
import shutil

import pytest

from csot_bench.agents.blind import guess_weights
from csot_bench.audit import blind_chance
from csot_bench.eval.cli import main as csot_eval
from csot_bench.eval.selection import select_episodes
from csot_bench.tasks import TASKS

ARGS = ["--suite", "task", "--split", "test", "--episodes", "4", "--num-envs", "1", "--no-progress"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("blind")
    out = {}
    for agent in ("scripted", "scripted-relation-blind"):
        out[agent] = str(root / agent)
        assert csot_eval(["--agent", agent, *ARGS, "--out", out[agent]]) == 0
    return out


def _table_with_zero_off_diagonal(path: str) -> str:
    """A cross-success file with every off-diagonal pair the played episodes can draw, each at rate 0."""
    keys = {
        key
        for ref in select_episodes("task", "test", 4)
        for key in guess_weights("scripted-relation-blind", ref.spec)
        if key[0] != key[1]
    }
    pairs = [{"guess": g, "instructed": i, "episodes": 10, "successes": 0} for g, i in sorted(keys)]
    with open(path, "w") as f:
        json.dump({"pairs": pairs}, f)
    return path


def test_chance_is_the_scripted_success_over_the_relations(runs, tmp_path):
    table = _table_with_zero_off_diagonal(str(tmp_path / "t.json"))
    rows = blind_chance.blind_rows(runs["scripted-relation-blind"], runs["scripted"], [table])
    with open(os.path.join(runs["scripted"], "results.jsonl")) as f:
        scripted = [json.loads(line) for line in f]
    with open(os.path.join(runs["scripted-relation-blind"], "results.jsonl")) as f:
        blind = [json.loads(line) for line in f]
    assert sum(r.episodes for r in rows) == len(blind) == 12
    for row in rows:
        own = [r["success"] for r in scripted if r["task"] == row.task]
        assert row.chance == pytest.approx(sum(own) / len(own) / len(TASKS[row.task].relations or [None]))
        assert row.measured == pytest.approx(sum(r["success"] for r in blind if r["task"] == row.task) / row.episodes)
    assert {r.task for r in rows} >= {"push", "place-beside"}


def test_bad_input_names_the_problem(runs, tmp_path, capsys):
    table = _table_with_zero_off_diagonal(str(tmp_path / "t.json"))
    with pytest.raises(ValueError, match="not of a blind baseline"):
        blind_chance.blind_rows(runs["scripted"], runs["scripted"], [table])
    with pytest.raises(ValueError, match="not of the scripted agent"):
        blind_chance.blind_rows(runs["scripted-relation-blind"], runs["scripted-relation-blind"], [table])
    with pytest.raises(ValueError, match="no config.json"):
        blind_chance.blind_rows(str(tmp_path), runs["scripted"], [table])
    other = str(tmp_path / "other")
    shutil.copytree(runs["scripted-relation-blind"], other)
    cfg_path = os.path.join(other, "config.json")
    with open(cfg_path) as f:
        cfg = json.load(f)
    cfg["list_checksums"]["task_test_L1"] = "0" * 64
    with open(cfg_path, "w") as f:
        json.dump(cfg, f)
    with pytest.raises(ValueError, match="other episode lists"):
        blind_chance.blind_rows(other, runs["scripted"], [table])
    with pytest.raises(SystemExit) as e:
        blind_chance.main([other, "--scripted", runs["scripted"], "--tables", table])
    assert e.value.code == 2 and "other episode lists" in capsys.readouterr().err


def test_cli_prints_a_row_per_task(runs, tmp_path, capsys):
    table = _table_with_zero_off_diagonal(str(tmp_path / "t.json"))
    assert blind_chance.main([runs["scripted-relation-blind"], "--scripted", runs["scripted"], "--tables", table]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("| scripted-relation-blind |")]
    assert {ln.split("|")[2].strip() for ln in lines} == {"reach", "lift", "place-in", "push", "place-beside"}
