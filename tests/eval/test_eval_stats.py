"""Wilson intervals against a direct computation, and the summary's intervals against the records."""

from __future__ import annotations

import numpy as np
import pytest

from csot_bench.eval.stats import Z95, wilson
from csot_bench.eval.summary import records_frame, summarize, table1_row


def wilson_direct(k: int, n: int) -> tuple[float, float]:
    """The interval's ends are the roots p of (k/n - p)^2 = z^2 p (1 - p) / n (Wilson 1927), solved with numpy."""
    ph, z2 = k / n, Z95**2
    # (1 + z2/n) p^2 - (2 ph + z2/n) p + ph^2 = 0
    roots = np.roots([1 + z2 / n, -(2 * ph + z2 / n), ph**2]).real
    return float(roots.min()), float(roots.max())


@pytest.mark.parametrize("k,n", [(0, 1), (1, 1), (0, 20), (7, 20), (20, 20), (13, 70), (35, 70), (69, 70), (450, 880)])
def test_wilson_matches_direct_formula(k, n):
    lo, hi = wilson(k, n)
    dlo, dhi = wilson_direct(k, n)
    assert lo == pytest.approx(max(dlo, 0.0), abs=1e-9)
    assert hi == pytest.approx(min(dhi, 1.0), abs=1e-9)
    assert lo <= k / n <= hi


def test_wilson_known_value_and_bad_input():
    # 7/20: the standard textbook value of the Wilson 95% interval is [0.1812, 0.5671]
    lo, hi = wilson(7, 20)
    assert (round(lo, 4), round(hi, 4)) == (0.1812, 0.5671)
    for k, n in [(3, 2), (-1, 5)]:
        with pytest.raises(ValueError, match="successes"):
            wilson(k, n)


def _records(rng: np.random.Generator):
    recs = []
    for suite in ("scene", "object"):
        for split, level in [("train", 0), ("test", 1), ("test", 2)]:
            for i in range(int(rng.integers(5, 30))):
                recs.append(
                    {
                        "id": f"{suite}_{split}_{level}/{i}",
                        "suite": suite,
                        "split": split,
                        "level": level,
                        "task": ["reach", "lift"][i % 2],
                        "success": bool(rng.random() < 0.6),
                        "agent": "x",
                        "privileged": False,
                        "error": None,
                        "factors": {
                            "object.category": ["can", "box", "ball"][i % 3],
                            "object.scale": float(rng.random()),
                        },
                    }
                )
    return recs


def test_summary_intervals_equal_direct_computation():
    recs = _records(np.random.default_rng(11))
    s = summarize(recs)
    for row in s["by_list"].itertuples():
        sel = [r for r in recs if (r["suite"], r["split"], r["level"]) == (row.suite, row.split, row.level)]
        k = sum(r["success"] for r in sel)
        assert (row.episodes, row.successes) == (len(sel), k)
        dlo, dhi = wilson_direct(k, len(sel))
        assert row.ci_low == pytest.approx(max(dlo, 0), abs=1e-9) and row.ci_high == pytest.approx(
            min(dhi, 1), abs=1e-9
        )
    for row in s["by_task"].itertuples():
        sel = [
            r
            for r in recs
            if (r["suite"], r["split"], r["level"], r["task"]) == (row.suite, row.split, row.level, row.task)
        ]
        assert row.success == pytest.approx(np.mean([r["success"] for r in sel]))
    # gap = train - test, pooled over levels, per axis
    g = s["gaps"].set_index(["suite", "level"])
    for suite in ("scene", "object"):
        tr = np.mean([r["success"] for r in recs if r["suite"] == suite and r["split"] == "train"])
        te = np.mean([r["success"] for r in recs if r["suite"] == suite and r["split"] == "test"])
        assert g.loc[(suite, "all"), "gap"] == pytest.approx(tr - te)
    # per factor value
    f = s["factors"]
    row = f[(f.suite == "scene") & (f.split == "test") & (f.factor == "object.category") & (f.value == "can")].iloc[0]
    sel = [
        r for r in recs if r["suite"] == "scene" and r["split"] == "test" and r["factors"]["object.category"] == "can"
    ]
    assert row.episodes == len(sel) and row.success == pytest.approx(np.mean([r["success"] for r in sel]))
    assert set(f[f.factor == "object.scale"].value.unique()).__len__() <= 3  # continuous factor binned


def test_table1_row_cells():
    recs = _records(np.random.default_rng(5))
    row = table1_row(records_frame(recs))
    train = [r["success"] for r in recs if r["split"] == "train"]
    assert row["Fine-tuned"]["success"] == pytest.approx(np.mean(train))
    assert row["Task"] is None and row["Compound"] is None
    assert row["Mean"] == pytest.approx((row["Scene"]["success"] + row["Object"]["success"]) / 2)
    assert row["Gap"] == pytest.approx(row["Fine-tuned"]["success"] - row["Mean"])
