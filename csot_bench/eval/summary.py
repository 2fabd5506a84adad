"""Summary of an evaluation: success with Wilson 95% intervals per list, suite/split, task and factor value, the
generalization gaps (train minus test) per axis and level, and a table in the shape of the paper's Table 1.

The paper (trirelvla.tex, Table 1) reports fine-tuned success per axis; its Figs. 4-5 show generalization per
axis. Here each axis (suite) has a train list (the fine-tuning distribution) and test lists at levels 1-3.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np
import pandas as pd

from csot_bench.eval.stats import wilson
from csot_bench.suites import get_suite, suite_names

NUMERIC_BINS = 3
"""Continuous factors (light azimuth, object scale, ...) are binned into this many quantile bins."""


def _rate_rows(df: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    if df.empty:
        return pd.DataFrame(columns=[*keys, "episodes", "successes", "success", "ci_low", "ci_high"])
    g = df.groupby(keys, sort=True, dropna=False)["success"].agg(episodes="size", successes="sum").reset_index()
    order = {"suite": {s: i for i, s in enumerate(suite_names(external=False))}, "split": {"train": 0, "test": 1}}
    g = g.sort_values(
        [k for k in keys], key=lambda c: c.map(order[c.name]) if c.name in order else c, kind="stable"
    ).reset_index(drop=True)
    g["successes"] = g["successes"].astype(int)
    g["success"] = g["successes"] / g["episodes"]
    ci = [wilson(int(k), int(n)) for k, n in zip(g["successes"], g["episodes"])]
    g["ci_low"], g["ci_high"] = [c[0] for c in ci], [c[1] for c in ci]
    return g


def records_frame(records: list[dict[str, Any]]) -> pd.DataFrame:
    df = pd.DataFrame(records)
    if not df.empty:
        df["success"] = df["success"].astype(bool)
        df["level"] = df["level"].astype(int)
    return df


def _rate(df: pd.DataFrame) -> tuple[int, int]:
    return int(df["success"].sum()), len(df)


def gaps(df: pd.DataFrame) -> pd.DataFrame:
    """Per axis and level ('all' = test levels pooled): train success, test success and train - test."""
    rows = []
    for suite in [s for s in suite_names(external=False) if s in set(df.get("suite", []))]:
        d = df[df["suite"] == suite]
        train, test = d[d["split"] == "train"], d[d["split"] == "test"]
        if train.empty or test.empty:
            continue
        k_tr, n_tr = _rate(train)
        for level, part in [
            ("all", test),
            *((str(lv), test[test["level"] == lv]) for lv in sorted(test["level"].unique())),
        ]:
            k, n = _rate(part)
            rows.append(
                {
                    "suite": suite,
                    "level": level,
                    "train_success": k_tr / n_tr,
                    "train_episodes": n_tr,
                    "test_success": k / n,
                    "test_episodes": n,
                    "gap": k_tr / n_tr - k / n,
                }
            )
    return pd.DataFrame(
        rows, columns=["suite", "level", "train_success", "train_episodes", "test_success", "test_episodes", "gap"]
    )


def factor_breakdown(df: pd.DataFrame) -> pd.DataFrame:
    """Success per (suite, split, factor, value), and its gap to the suite's train success."""
    if df.empty or "factors" not in df:
        return pd.DataFrame()
    fac = pd.json_normalize(df["factors"].tolist())
    fac.index = df.index
    rows = []
    train_rate = {s: d["success"].mean() for s, d in df[df["split"] == "train"].groupby("suite")}
    for name in sorted(fac.columns):
        col = fac[name]
        if pd.api.types.is_float_dtype(col) and col.nunique() > 2 * NUMERIC_BINS:
            col = pd.qcut(col, NUMERIC_BINS, duplicates="drop").astype(str)
        else:
            col = col.astype(str)
        part = df[["suite", "split", "success"]].assign(factor=name, value=col)
        rows.append(_rate_rows(part, ["suite", "split", "factor", "value"]))
    out = pd.concat(rows, ignore_index=True)
    out["gap_to_train"] = [train_rate.get(s, np.nan) - r for s, r in zip(out["suite"], out["success"])]
    return out


def table1_row(df: pd.DataFrame) -> dict[str, Any]:
    """One agent's row of the Table 1-shaped table: fine-tuned (train) success, test success per axis, mean, gap.

    Each cell is {"success", "ci_low", "ci_high", "episodes"} or None where the run has no such episodes.
    """

    def cell(part: pd.DataFrame):
        if part.empty:
            return None
        k, n = _rate(part)
        lo, hi = wilson(k, n)
        return {"success": k / n, "ci_low": lo, "ci_high": hi, "episodes": n}

    row = {"Fine-tuned": cell(df[df["split"] == "train"])}
    tests = df[df["split"] == "test"]
    titles = [get_suite(s).title for s in suite_names(external=False)]
    for suite, title in zip(suite_names(external=False), titles):
        row[title] = cell(tests[tests["suite"] == suite])
    axes = [row[t]["success"] for t in titles if row[t] is not None]
    row["Mean"] = float(np.mean(axes)) if axes else None
    if row["Mean"] is not None and row["Fine-tuned"] is not None:
        row["Gap"] = row["Fine-tuned"]["success"] - row["Mean"]
    else:
        row["Gap"] = None
    return row


TABLE1_COLUMNS = ["Fine-tuned", "Scene", "Object", "Task", "Compound", "Mean", "Gap"]


def format_table1(rows: dict[str, dict[str, Any]], groups: dict[str, str] | None = None) -> str:
    """Text table: one line per agent (grouped like the paper's Implicit / Structured), success in % with the
    Wilson 95% interval; Mean is the mean of the axes' test success, Gap = Fine-tuned - Mean."""

    def fmt(c):
        if c is None:
            return "--"
        if isinstance(c, float):
            return f"{100 * c:.1f}"
        return f"{100 * c['success']:.1f} [{100 * c['ci_low']:.0f},{100 * c['ci_high']:.0f}]"

    groups = groups or {}
    header = ["Group", "Agent", *TABLE1_COLUMNS]
    lines = [[groups.get(a, ""), a, *(fmt(r.get(c)) for c in TABLE1_COLUMNS)] for a, r in rows.items()]
    widths = [max(len(x) for x in col) for col in zip(header, *lines)]
    sep = "-+-".join("-" * w for w in widths)
    out = [" | ".join(h.ljust(w) for h, w in zip(header, widths)), sep]
    out += [" | ".join(x.ljust(w) for x, w in zip(line, widths)) for line in lines]
    out.append(
        "Fine-tuned = train lists; Scene/Object/Task/Compound = test lists (levels 1-3 pooled); "
        "success % [Wilson 95% CI]; Mean = mean over axes; Gap = Fine-tuned - Mean."
    )
    return "\n".join(out)


def _first_step(df: pd.DataFrame) -> dict[str, int]:
    """task -> successes on the very first step: episodes whose goal already held at reset (a list or task bug)."""
    if "steps" not in df:
        return {}
    hit = df[df["success"] & (df["steps"] <= 1)]
    return {str(k): int(v) for k, v in hit.groupby("task").size().items()}


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Every table of the summary as JSON-ready lists of rows (see the module docstring)."""
    df = records_frame(records)
    if df.empty:
        raise ValueError("no results to summarise")
    agent = str(df["agent"].iloc[0])
    privileged = bool(df["privileged"].any())
    by_list = _rate_rows(df, ["suite", "split", "level"])
    by_suite_split = _rate_rows(df, ["suite", "split"])
    by_split = _rate_rows(df, ["split"])
    by_task = _rate_rows(df, ["suite", "split", "level", "task"])
    errors = df["error"].notna() if "error" in df else pd.Series(False, index=df.index)
    unstable = df["physics_unstable"].fillna(False).astype(bool) if "physics_unstable" in df else errors & False
    out = {
        "agent": agent,
        "privileged": privileged,
        "episodes": len(df),
        "successes": int(df["success"].sum()),
        "errors": int(errors.sum()),
        "physics_unstable": int(unstable.sum()),
        "first_step_successes": _first_step(df),
        "by_list": by_list,
        "by_suite_split": by_suite_split,
        "by_split": by_split,
        "by_task": by_task,
        "gaps": gaps(df),
        "factors": factor_breakdown(df),
        "table1": table1_row(df),
    }
    return out


TABLES = ("by_list", "by_suite_split", "by_split", "by_task", "gaps", "factors")


def to_jsonable(summary: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in summary.items():
        out[k] = json.loads(v.to_json(orient="records")) if isinstance(v, pd.DataFrame) else v
    return out


def write_summary(summary: dict[str, Any], out_dir: str, plots: bool = True) -> dict[str, str]:
    """summary.json, one CSV per table, table1.txt and the PNG plots; returns name -> path."""
    os.makedirs(out_dir, exist_ok=True)
    paths = {"json": os.path.join(out_dir, "summary.json")}
    with open(paths["json"], "w") as f:
        json.dump(to_jsonable(summary), f, indent=1)
    for name in TABLES:
        paths[name] = os.path.join(out_dir, f"summary_{name}.csv")
        summary[name].to_csv(paths[name], index=False)
    text = format_table1(
        {summary["agent"]: summary["table1"]}, {summary["agent"]: "privileged" if summary["privileged"] else ""}
    )
    paths["table1"] = os.path.join(out_dir, "table1.txt")
    with open(paths["table1"], "w") as f:
        f.write(text + "\n")
    if plots:
        from csot_bench.eval.plots import plot_axes, plot_factors, plot_levels

        paths["axes_png"] = plot_axes(summary, os.path.join(out_dir, "generalization_axes.png"))
        paths["levels_png"] = plot_levels(summary, os.path.join(out_dir, "generalization_levels.png"))
        factors_png = plot_factors(summary, os.path.join(out_dir, "generalization_factors.png"))
        if factors_png:
            paths["factors_png"] = factors_png
    return paths
