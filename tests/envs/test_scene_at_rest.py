"""Scenes stay at rest: with the arm still, no object rolls or topples by itself (`csot_bench.audit.rest`), and the
audit does catch an object that would (an egg standing on its tip, as the test distractor pool once had it)."""

from __future__ import annotations

import pytest

from csot_bench.audit import rest
from csot_bench.factors import pools


@pytest.mark.parametrize("cell", [("scene", "train", 1), ("scene", "test", 3), ("object", "test", 3)])
def test_nothing_moves_by_itself(cell):
    row = rest.audit(*cell, n=4)
    assert row["n"] == 4
    assert row["drifted"] == 0, f"{cell}: objects drifted by themselves: {dict(row['categories'])}"
    assert row["worst"] <= rest.DRIFT


def test_the_audit_catches_an_egg_on_its_tip(monkeypatch):
    egg = pools.DISTRACTORS["egg"]
    monkeypatch.setitem(
        pools.DISTRACTORS, "egg", pools.Category("egg", "ellipsoid", (0.016, 0.016, 0.028), upright=False)
    )
    monkeypatch.setitem(pools.DISTRACTOR_POOLS, "test", ("egg",))  # every distractor an egg
    row = rest.audit("scene", "test", 1, n=2)
    assert row["drifted"] == 2 and set(row["categories"]) == {"egg"}, row
    assert row["worst"] > 0.02  # far past the 2 cm an object the instruction does not name may move
    assert egg.size[2] < egg.size[0]  # the pool's egg lies on its side
