"""Submission validation: valid files pass, each kind of malformed file is rejected with its reason, and every
file in leaderboards/ is valid (this test is how CI validates the leaderboard)."""

from __future__ import annotations

import copy
import glob
import json
import os

import pytest
from leaderboard_helpers import make_submission

from csot_bench.eval.config import EvalConfig
from csot_bench.eval.selection import list_checksums
from csot_bench.eval.stats import wilson
from csot_bench.eval.submit import access_record, agent_access, build_submission, provenance, submission_digest
from csot_bench.leaderboard.cli import check_any, main
from csot_bench.leaderboard.paths import leaderboard_dir
from csot_bench.leaderboard.validate import SubmissionError, load_schema, validate_submission


def test_valid_submission_passes(valid):
    validate_submission(valid)
    assert valid["total"]["episodes"] == 2 * 16 and valid["privileged"] is False


def _break(sub, what):
    if what == "missing field":
        del sub["checkpoint_hash"]
    elif what == "success above 1":
        sub["results"][0]["success"] = 1.2
    elif what == "success below 0":
        sub["splits"][0]["success"] = -0.1
    elif what == "rate disagrees with counts":
        r = sub["results"][0]
        r["successes"] = 1 if r["successes"] == 0 else 0
    elif what == "level counts disagree with the list":
        r = sub["results"][0]
        r["episodes"] += 1  # self-consistent cell (rate, Wilson interval), but not what the list holds
        r["success"] = r["successes"] / r["episodes"]
        r["ci_low"], r["ci_high"] = wilson(r["successes"], r["episodes"])
    elif what == "split counts do not add up":
        s = sub["splits"][0]
        s["episodes"] += 2
        s["successes"] += 1
        s["success"] = s["successes"] / s["episodes"]
        s["ci_low"], s["ci_high"] = wilson(s["successes"], s["episodes"])
    elif what == "wrong checksum":
        name = next(iter(sub["episode_lists"]["checksums"]))
        sub["episode_lists"]["checksums"][name] = "0" * 64
    elif what == "interval misses the rate":
        r = sub["results"][0]
        r["ci_low"], r["ci_high"] = 0.95, 1.0
    elif what == "unknown field":
        sub["score"] = 99
    return sub


CASES = {
    "missing field": "'checkpoint_hash' is a required property",
    "success above 1": "1.2 is greater than the maximum of 1",
    "success below 0": "-0.1 is less than the minimum of 0",
    "rate disagrees with counts": "disagrees with",
    "level counts disagree with the list": "but the list",
    "split counts do not add up": "but its levels add up to",
    "wrong checksum": "scored on other episodes",
    "interval misses the rate": "does not contain the success rate",
    "unknown field": "Additional properties are not allowed ('score'",
}


@pytest.mark.parametrize("what", list(CASES))
def test_malformed_submission_rejected_with_reason(valid, what):
    with pytest.raises(SubmissionError, match=CASES[what].replace("(", r"\(").replace(")", r"\)")):
        validate_submission(_break(valid, what))


def test_semantic_success_outside_unit_interval_without_schema(valid):
    """The semantic check catches it too (a schema-less path: the reason names the cell)."""
    from csot_bench.leaderboard.validate import semantic_check

    valid["total"]["success"] = 1.5
    with pytest.raises(SubmissionError, match=r"total: success 1.5 is outside \[0, 1\]"):
        semantic_check(valid)


def test_cli_rejects_with_reason_and_exit_1(valid, tmp_path, capsys):
    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    good.write_text(json.dumps(valid))
    bad.write_text(json.dumps(_break(valid, "wrong checksum")))
    assert main(["validate", str(good)]) == 0
    assert main(["validate", str(good), str(bad)]) == 1
    err = capsys.readouterr().err
    assert "rejected:" in err and "bad.json" in err and "scored on other episodes" in err


def test_every_file_in_leaderboards_is_valid():
    files = sorted(glob.glob(os.path.join(leaderboard_dir(), "**", "*.json"), recursive=True))
    weights = os.path.join(leaderboard_dir(), "weights") + os.sep  # checkpoints; judged through their rows' hashes
    files = [f for f in files if not f.startswith(weights)]
    assert any(os.path.basename(f) == "paper_reported.json" for f in files)
    for f in files:
        check_any(f)  # raises with the reason


def _forge(sub, what):
    """Hand edits the validator must catch; each leaves the cells, counts and checksums of the lists intact."""
    acc = sub["agent_access"]
    if what == "config checksums disagree":
        name = next(iter(sub["config"]["list_checksums"]))
        sub["config"]["list_checksums"][name] = "0" * 64
    elif what == "unknown field in results":
        sub["results"][0]["bonus"] = 1
    elif what == "unknown field in config":
        sub["config"]["obs_mode"] = "rgb"
    elif what == "privileged flipped":
        sub["privileged"] = False
    elif what == "privileged flipped, agent renamed":
        sub["privileged"], sub["agent"], sub["config"]["agent"] = False, "my-vla", "my-vla"
    elif what == "access record declared unprivileged":
        acc["privileged"] = False
    elif what == "access record renamed and rewritten":  # consistent record, everything renamed, old digest
        sub["privileged"], sub["agent"], sub["config"]["agent"] = False, "my-vla", "my-vla"
        acc.update(access_record("my-vla", acc["version"], False, "rgb", sub["config"]["cameras"]))
    elif what == "registered agent declared unprivileged":  # a consistent forgery, digest recomputed
        sub["privileged"] = False
        acc.update(access_record("scripted", acc["version"], False, "rgb", sub["config"]["cameras"]))
        sub["digest"] = submission_digest(sub)
    elif what == "config edited":
        sub["config"]["seed"] = 5
    elif what == "version edited":
        sub["version"] = "2"
    elif what == "checkpoint hash disagrees":
        sub["checkpoint_hash"] = "a" * 64
    return sub


FORGERIES = {
    "config checksums disagree": r"config.list_checksums disagree with episode_lists.checksums for \['",
    "unknown field in results": r"at results/0: Additional properties are not allowed \('bonus'",
    "unknown field in config": r"at config: Additional properties are not allowed \('obs_mode'",
    "privileged flipped": r"privileged is false, but the run's access record .* implies true",
    "privileged flipped, agent renamed": r"agent name disagrees: agent 'my-vla', config.agent 'my-vla', "
    r"agent_access.name 'scripted' \(renamed agent\)",
    "access record declared unprivileged": r"agent_access: obs_keys \['state'\] is not what the harness hands",
    "access record renamed and rewritten": r"digest .* is not the sha256 .*: the file was edited after csot-eval",
    "registered agent declared unprivileged": r"agent 'scripted' is registered with privileged true, but the access",
    "config edited": r"digest .* the file was edited",
    "version edited": r"version '2' disagrees with the access record's '1'",
    "checkpoint hash disagrees": r"checkpoint_hash disagrees with config.checkpoint_hash",
}


@pytest.fixture(scope="module")
def _privileged() -> dict:
    return make_submission("scripted", privileged=True, p=0.9)


@pytest.mark.parametrize("what", list(FORGERIES))
def test_forgery_rejected_with_reason(_privileged, what):
    sub = copy.deepcopy(_privileged)
    validate_submission(sub)
    with pytest.raises(SubmissionError, match=FORGERIES[what]):
        validate_submission(_forge(sub, what))


def test_schema_config_is_what_csot_eval_writes():
    config = load_schema()["properties"]["config"]
    written = set(EvalConfig(agent="random").result_fields())
    assert config["additionalProperties"] is False and set(config["properties"]) == written
    assert set(config["required"]) == written
    for name in ("level_cell", "split_cell", "cell"):
        assert load_schema()["$defs"][name]["additionalProperties"] is False


def test_build_submission_needs_a_matching_access_record(_privileged):
    cfg = EvalConfig(
        agent="random", suite="scene", split="train", episodes=1, list_checksums=list_checksums("scene", "train")
    )
    rec = [{"id": "x", "suite": "scene", "split": "train", "level": 0, "success": False, "privileged": False}]
    with pytest.raises(ValueError, match="no record of the agent's observation access"):
        build_submission(cfg, rec, prov=provenance())
    access = access_record("random", "1", True, "rgb", cfg.cameras)
    with pytest.raises(ValueError, match="disagree with the run's access record"):
        build_submission(cfg, rec, prov=provenance(access))
    with pytest.raises(ValueError, match="access record is of agent 'scripted'"):
        build_submission(cfg, rec, prov=provenance({**access, "name": "scripted"}))


def test_the_run_records_the_agents_access(tmp_path):
    from csot_bench.agents import make_agent
    from csot_bench.eval.runner import ConfigMismatchError, _write_provenance

    random_access = agent_access(make_agent("random"), "random", ("agentview", "wrist"))
    assert random_access["obs_mode"] == "state" and random_access["obs_keys"] == ["proprio"]
    assert not (random_access["masks"] or random_access["state"] or random_access["privileged"])
    rgb = access_record("vla", "1", False, "rgb", ("agentview", "wrist"))
    assert rgb["obs_keys"] == ["agentview_rgb", "instruction", "proprio", "wrist_rgb"] and not rgb["masks"]
    assert access_record("vla", "1", True, "rgb", ("agentview",))["masks"]
    scripted_access = agent_access(make_agent("scripted"), "scripted", ("agentview",))
    assert scripted_access["obs_keys"] == ["state"] and scripted_access["state"] and scripted_access["privileged"]
    _write_provenance(str(tmp_path), random_access)
    with open(tmp_path / "provenance.json") as f:
        assert json.load(f)["agent_access"] == random_access
    _write_provenance(str(tmp_path), random_access)  # a resume with the same access
    with pytest.raises(ConfigMismatchError, match="granted other observation access"):
        _write_provenance(str(tmp_path), {**random_access, "masks": True})
