"""Submission validation: valid files pass, each kind of malformed file is rejected with its reason, and every
file in leaderboards/ is valid (this test is how CI validates the leaderboard)."""

from __future__ import annotations

import glob
import json
import os

import pytest

from csot_bench.eval.stats import wilson
from csot_bench.leaderboard.cli import check_any, main
from csot_bench.leaderboard.paths import leaderboard_dir
from csot_bench.leaderboard.validate import SubmissionError, validate_submission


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
    assert any(os.path.basename(f) == "paper_reported.json" for f in files)
    for f in files:
        check_any(f)  # raises with the reason
