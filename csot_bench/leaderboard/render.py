"""`leaderboards/README.md` from the submission files (pandas): sorted tables with Wilson 95% intervals.

Measured rows (simulated CSOT-Bench) are sorted by mean test success; privileged agents (they read masks or
simulator state) are listed in their own block and marked. The paper's reported numbers follow in a separate
section: they come from the paper's real-robot benchmark and LIBERO and are not comparable.
"""

from __future__ import annotations

import glob
import json
import os
from typing import Any

import pandas as pd

from csot_bench.episodes.lists import EPISODE_LIST_VERSION
from csot_bench.eval.stats import wilson
from csot_bench.leaderboard.paths import leaderboard_dir
from csot_bench.leaderboard.validate import validate_file

AXES = [("scene", "Scene"), ("object", "Object"), ("task", "Task"), ("compound", "Compound")]


def submission_files(root: str | None = None) -> list[str]:
    return sorted(glob.glob(os.path.join(root or leaderboard_dir(), "submissions", "*.json")))


def _cell(k: int, n: int) -> dict[str, Any] | None:
    if n == 0:
        return None
    lo, hi = wilson(k, n)
    return {"success": k / n, "ci_low": lo, "ci_high": hi, "episodes": n}


def _fmt(c: dict[str, Any] | None) -> str:
    if c is None:
        return "–"
    return f"{100 * c['success']:.1f} [{100 * c['ci_low']:.1f}, {100 * c['ci_high']:.1f}]"


def row_label(agent: str, path: str) -> str:
    """The agent's name, with the submission's file name when they differ (a second seed: `trirelvla (trirelvla-s1)`)."""
    stem = os.path.splitext(os.path.basename(path))[0]
    return agent if stem == agent else f"{agent} ({stem})"


def submission_row(sub: dict[str, Any], path: str) -> dict[str, Any]:
    splits = pd.DataFrame(sub["splits"])
    train = splits[splits["split"] == "train"]
    row: dict[str, Any] = {
        "agent": sub["agent"],
        "version": sub["version"],
        "privileged": sub["privileged"],
        "fine_tuned": _cell(int(train["successes"].sum()), int(train["episodes"].sum())),
    }
    tests = []
    for suite, title in AXES:
        t = splits[(splits["suite"] == suite) & (splits["split"] == "test")]
        row[title] = _cell(int(t["successes"].sum()), int(t["episodes"].sum()))
        if row[title] is not None:
            tests.append(row[title]["success"])
    row["mean"] = sum(tests) / len(tests) if tests else None
    row["gap"] = row["fine_tuned"]["success"] - row["mean"] if row["fine_tuned"] and tests else None
    row["episodes"] = sub["total"]["episodes"]
    row["date"], row["commit"] = sub["date"][:10], (sub["commit"] or "")[:8]
    row["file"] = os.path.basename(path)
    row["notes"] = sub.get("notes", "")
    return row


def leaderboard_frame(paths: list[str]) -> pd.DataFrame:
    rows = [submission_row(validate_file(p), p) for p in paths]
    df = pd.DataFrame(rows)
    if df.empty:
        return df
    df["_mean"] = df["mean"].fillna(-1.0)
    return df.sort_values(["privileged", "_mean", "agent"], ascending=[True, False, True]).drop(columns="_mean")


def _markdown(header: list[str], lines: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(x.replace("|", "/") for x in line) + " |" for line in lines]
    return "\n".join(out)


def measured_table(df: pd.DataFrame) -> str:
    header = [
        "Agent",
        "Version",
        "Fine-tuned (train)",
        *(t for _, t in AXES),
        "Mean test",
        "Gap",
        "Episodes",
        "Date",
        "Commit",
    ]
    lines = []
    for r in df.itertuples():
        label = row_label(r.agent, r.file)
        name = f"{label} † (privileged)" if r.privileged else label
        lines.append(
            [
                name,
                str(r.version),
                _fmt(r.fine_tuned),
                *(_fmt(getattr(r, t)) for _, t in AXES),
                "–" if pd.isna(r.mean) else f"{100 * r.mean:.1f}",
                "–" if r.gap is None or pd.isna(r.gap) else f"{100 * r.gap:+.1f}",
                str(r.episodes),
                r.date,
                f"`{r.commit}`" if r.commit else "–",
            ]
        )
    return _markdown(header, lines)


def level_table(paths: list[str]) -> str:
    """Success per (suite, level) for every submission."""
    header, lines = None, []
    for p in paths:
        sub = validate_file(p)
        cells = {(r["suite"], r["level"]): r for r in sub["results"]}
        keys = [(s, lv) for s, _ in AXES for lv in range(4)]
        header = header or ["Agent", *(f"{s} {'train' if lv == 0 else f'L{lv}'}" for s, lv in keys)]
        label = row_label(sub["agent"], p)
        name = f"{label} †" if sub["privileged"] else label
        lines.append([name, *(f"{100 * cells[k]['success']:.1f}" if k in cells else "–" for k in keys)])
    return _markdown(header, lines) if header else ""


def paper_section(root: str) -> str:
    path = os.path.join(root, "paper_reported.json")
    if not os.path.exists(path):
        return ""
    with open(path) as f:
        data = json.load(f)
    header = [
        "Group",
        "Method",
        "LIBERO Spatial",
        "Object",
        "Goal",
        "Long",
        "Avg",
        "CSOT-Bench (real) Scene",
        "Object",
        "Task",
        "Avg",
    ]
    num = lambda v: "–" if v is None else f"{v:.1f}"
    lines = [
        [
            r["group"],
            r["method"],
            *(num(v) for v in r["libero"].values()),
            *(num(v) for v in r["csot_bench_real"].values()),
        ]
        for r in data["rows"]
    ]
    return (
        "## Reported in the paper (not comparable)\n\n"
        f"**{data['note']}** Source: {data['source']}. Metric: {data['metric']}.\n\n" + _markdown(header, lines) + "\n"
    )


def render(root: str | None = None) -> str:
    """The README text; every submission is validated first (an invalid one raises SubmissionError)."""
    root = root or leaderboard_dir()
    paths = submission_files(root)
    df = leaderboard_frame(paths)
    parts = [
        "# CSOT-Bench leaderboard",
        "",
        "<!-- Generated by `csot-leaderboard render` from leaderboards/submissions/*.json; do not edit. -->",
        "",
        f"Success rate (%) on the simulated CSOT-Bench fixed episode lists {EPISODE_LIST_VERSION} (every row "
        "validated against their checksums), with Wilson 95% intervals in brackets. Fine-tuned = the train lists "
        "of every suite pooled; Scene / Object / Task / Compound = each axis's test lists (levels 1-3 pooled); "
        "Mean test = mean over the axes; Gap = Fine-tuned − Mean test. Sorted by mean test success. † = privileged: the agent read simulator state (an upper bound, "
        "not a policy from pixels).",
        "",
    ]
    if df.empty:
        parts += ["No submissions yet.", ""]
    else:
        parts += [
            "## Measured on simulated CSOT-Bench",
            "",
            measured_table(df),
            "",
            "### Per suite and level",
            "",
            level_table(list(df["file"].map(lambda f: os.path.join(root, "submissions", f)))),
            "",
        ]
        notes = [f"- `{r.file}`: {r.notes}" for r in df.itertuples() if r.notes]
        if notes:
            parts += ["Notes:", "", *notes, ""]
    parts += [
        "Submit: `csot-eval --agent NAME --suite all --split all --submit leaderboards/submissions/NAME.json`, "
        "then `csot-leaderboard validate leaderboards/submissions/NAME.json && csot-leaderboard render`.",
        "",
    ]
    paper = paper_section(root)
    if paper:
        parts += [paper]
    return "\n".join(parts)


def write_readme(root: str | None = None) -> str:
    root = root or leaderboard_dir()
    path = os.path.join(root, "README.md")
    with open(path, "w") as f:
        f.write(render(root))
    return path
