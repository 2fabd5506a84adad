"""Held-out continuous bands start a stated margin outside the train range; counts and placement are disjoint."""

import pytest

from csot_bench.audit import factors as audit
from csot_bench.factors import pools


@pytest.mark.parametrize("factor", list(audit.CONTINUOUS))
def test_every_level_band_starts_the_margin_outside_the_train_range(factor):
    table = audit.CONTINUOUS[factor][0]
    margins = audit.band_margins(table)
    assert min(margins.values()) >= pools.MARGINS[factor] - 1e-9, margins
    assert pools.MARGINS[factor] > 0


def test_distractor_counts_of_the_test_levels_are_disjoint_from_the_train_counts():
    lo, hi = pools.DISTRACTOR_COUNT["train"]
    train = set(range(lo, hi + 1))
    for level in pools.LEVELS:
        lo, hi = pools.DISTRACTOR_COUNT[level]
        assert not set(range(lo, hi + 1)) & train, level


def test_placement_rings_start_the_margin_outside_the_train_rectangle():
    rings = [pools.PLACEMENT_RINGS[lv] for lv in pools.LEVELS]
    assert rings[0][0] >= pools.MARGINS["placement"] > 0
    for (lo, hi), (lo2, _) in zip(rings, rings[1:]):
        assert lo < hi <= lo2


def test_the_core_floor_is_fixed_and_out_of_view_at_every_train_camera_pose():
    assert pools.FLOOR_TEXTURE in pools.TEXTURES["floor"]["train"]
    assert audit.floor_change("train") == 0.0
