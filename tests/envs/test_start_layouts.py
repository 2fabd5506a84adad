"""The relation tasks' start layouts give the instructed relation away neither by holding already nor by where the
target starts: the start-sector distribution does not depend on the instructed relation (`csot_bench.audit.layouts`).
"""

import pytest
from scipy.stats import chi2_contingency

from csot_bench.audit.layouts import SECTORS, audit

CELLS = [("scene", "train", 1), ("object", "test", 2), ("scene", "test", 3)]
"""Cells with more than one instructed relation per task: the train box, an object-shift ring, the most distractors."""


def _table(rows):
    table = [[row["sectors"][s] for s in SECTORS] for row in rows.values()]
    return [list(c) for c in zip(*table) if sum(c)]  # sectors x relations, empty sectors dropped


@pytest.mark.parametrize("task", ["push", "place-beside"])
@pytest.mark.parametrize("cell", CELLS)
def test_no_relation_holds_at_reset(task, cell):
    rows = audit(task, *cell, n=300)
    assert sum(row["any_holds"] for row in rows.values()) == 0
    assert sum(row["instructed_holds"] for row in rows.values()) == 0


@pytest.mark.parametrize("task", ["push", "place-beside"])
@pytest.mark.parametrize("cell", CELLS)
def test_start_sector_independent_of_relation(task, cell):
    rows = audit(task, *cell, n=600)
    assert len(rows) >= 2, "the cell should instruct several relations"
    p = chi2_contingency(_table(rows)).pvalue
    assert p > 1e-3, f"start sector depends on the instructed relation (chi-square p = {p:.2g}): {rows}"
