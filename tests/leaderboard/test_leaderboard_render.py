"""The README table: sorted by mean test success, privileged agents apart and marked, the paper's numbers in a
separate section flagged as not comparable; the paper file holds exactly the .tex table."""

from __future__ import annotations

import json
import os
import shutil

import pytest
from leaderboard_helpers import make_submission

from csot_bench.episodes.lists import EPISODE_LIST_VERSION
from csot_bench.leaderboard.paper import check_paper_file, extract_table1
from csot_bench.leaderboard.paths import leaderboard_dir
from csot_bench.leaderboard.render import render

PAPER_TEX = "/work/shared/paper/trirelvla.tex"


def test_render_sorts_and_separates(tmp_path):
    root = tmp_path / "lb"
    (root / "submissions").mkdir(parents=True)
    shutil.copy(os.path.join(leaderboard_dir(), "schema.json"), root / "schema.json")
    shutil.copy(os.path.join(leaderboard_dir(), "paper_reported.json"), root / "paper_reported.json")
    for name, priv, p in [("weak", False, 0.1), ("strong", False, 0.8), ("oracle", True, 0.95)]:
        (root / "submissions" / f"{name}.json").write_text(json.dumps(make_submission(name, priv, p, seed=1)))
    # a second seed of an agent: its own file, named beside the agent's name
    (root / "submissions" / "weak-s1.json").write_text(json.dumps(make_submission("weak", False, 0.05, seed=2)))
    os.environ["CSOT_LEADERBOARD_DIR"] = str(root)
    try:
        text = render(str(root))
    finally:
        del os.environ["CSOT_LEADERBOARD_DIR"]
    assert f"fixed episode lists {EPISODE_LIST_VERSION} (every row validated" in text
    measured, paper = text.split("## Reported in the paper (not comparable)")
    rows = [ln for ln in measured.split("### Per suite")[0].splitlines() if ln.startswith("| ") and "Agent" not in ln]
    assert [r.split("|")[1].strip() for r in rows] == ["strong", "weak", "weak (weak-s1)", "oracle † (privileged)"]
    levels = [ln.split("|")[1].strip() for ln in measured.split("### Per suite")[1].splitlines() if ln.startswith("| ")]
    assert levels[1:] == ["strong", "weak", "weak (weak-s1)", "oracle †"]
    assert "NOT comparable" in paper and "TriRelVLA (Ours)" in paper


@pytest.mark.skipif(not os.path.exists(PAPER_TEX), reason="the paper source is not here")
def test_paper_file_equals_the_tex_table():
    with open(PAPER_TEX) as f:
        rows = extract_table1(f.read())
    with open(os.path.join(leaderboard_dir(), "paper_reported.json")) as f:
        data = json.load(f)
    check_paper_file(data)
    assert data["rows"] == rows and len(rows) == 9
    tri = rows[-1]
    assert tri["method"] == "TriRelVLA (Ours)" and tri["csot_bench_real"]["average"] == 84.9


def test_paper_file_must_be_flagged():
    with pytest.raises(ValueError, match="comparable: false"):
        check_paper_file({"reported_by_paper": True, "comparable": True, "rows": []})
