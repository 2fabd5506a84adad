"""Per-axis generalization plots in the spirit of the paper's Figs. 4-5 (matplotlib, Agg backend, PNG)."""

from __future__ import annotations

import textwrap
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from csot_bench.suites import get_suite, suite_names  # noqa: E402


def _title(text: str, width_in: float, fontsize: float) -> str:
    """`text` wrapped onto as many lines as it needs to fit `width_in` inches at `fontsize` points (never clipped:
    agent names are arbitrary and long)."""
    chars = max(20, int(width_in * 72 / (0.55 * fontsize)))
    return "\n".join(textwrap.wrap(text, chars)) or text


def _err(rows) -> np.ndarray:
    err = np.array([[r.success - r.ci_low for r in rows], [r.ci_high - r.success for r in rows]]) * 100
    return np.clip(err, 0.0, None)  # rounding can make a zero-width side slightly negative


def plot_axes(summary: dict[str, Any], path: str) -> str:
    """Train vs test (levels pooled) success per axis, bars with Wilson 95% whiskers."""
    t = summary["by_suite_split"]
    suites = [s for s in suite_names(external=False) if s in set(t["suite"])]
    width = 1.6 * max(len(suites), 2) + 1.5
    fig, ax = plt.subplots(figsize=(width, 3.2))
    x = np.arange(len(suites))
    for j, (split, color) in enumerate([("train", "#4C72B0"), ("test", "#DD8452")]):
        rows = [r for s in suites for r in t[(t["suite"] == s) & (t["split"] == split)].itertuples()]
        xs = [float(x[suites.index(r.suite)]) + (j - 0.5) * 0.38 for r in rows]
        if rows:
            heights = [100.0 * float(r.success) for r in rows]
            label = "fine-tuned (train)" if split == "train" else "unseen (test)"
            ax.bar(xs, heights, 0.36, color=color, label=label)
            ax.errorbar(xs, heights, yerr=_err(rows), fmt="none", ecolor="black", capsize=3)
    ax.set_xticks(x, [get_suite(s).title for s in suites])
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 105)
    ax.set_title(_title(f"{summary['agent']}: generalization per axis (95% Wilson CI)", width - 1.0, 9), fontsize=9)
    ax.legend(fontsize=8, loc="upper right", framealpha=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_levels(summary: dict[str, Any], path: str) -> str:
    """Success against shift severity: level 0 = train list, 1-3 = test levels, one curve per axis."""
    t = summary["by_list"]
    fig, ax = plt.subplots(figsize=(4.6, 3.2))
    for j, suite in enumerate(s for s in suite_names(external=False) if s in set(t["suite"])):
        rows = sorted(t[t["suite"] == suite].itertuples(), key=lambda r: r.level)
        lv = np.array([r.level for r in rows]) + (j - 1.5) * 0.06  # side by side, whiskers apart
        ax.errorbar(
            lv, [100 * r.success for r in rows], yerr=_err(rows), marker="o", capsize=3, label=get_suite(suite).title
        )
    ax.set_xticks([0, 1, 2, 3], ["train", "L1", "L2", "L3"])
    ax.set_xlabel("shift severity")
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 105)
    ax.set_title(_title(f"{summary['agent']}: success per level", 3.6, 9), fontsize=9)
    ax.legend(fontsize=8, loc="upper right", framealpha=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


KEY_FACTORS = {
    "scene": "scene.table_texture",
    "object": "object.category",
    "task": "task.skill",
    "compound": "object.category",
}
"""The factor shown per axis in `plot_factors` (the one the axis's test split shifts most visibly)."""


def plot_factors(summary: dict[str, Any], path: str) -> str | None:
    """Test success per value of each axis's key factor (horizontal bars, Wilson 95% whiskers)."""
    f = summary["factors"]
    if f.empty:
        return None
    panels = [
        (s, KEY_FACTORS[s]) for s in suite_names(external=False) if ((f["suite"] == s) & (f["split"] == "test")).any()
    ]
    if not panels:
        return None
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.4), squeeze=False)
    for ax, (suite, factor) in zip(axes[0], panels):
        rows = list(f[(f["suite"] == suite) & (f["split"] == "test") & (f["factor"] == factor)].itertuples())
        ys = np.arange(len(rows))
        ax.barh(ys, [100 * r.success for r in rows], xerr=_err(rows), capsize=2, color="#DD8452")
        ax.set_yticks(ys, [f"{r.value} ({r.episodes})" for r in rows], fontsize=7)
        ax.set_xlim(0, 105)
        ax.set_xlabel("success (%)", fontsize=8)
        ax.set_title(f"{get_suite(suite).title} test: {factor}", fontsize=8)
    title = f"{summary['agent']}: success per factor value (unseen values, 95% Wilson CI)"
    fig.suptitle(_title(title, 3.2 * len(panels) - 0.5, 9), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
