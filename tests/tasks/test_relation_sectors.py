"""The spatial relations: 30-degree sectors about their axes, a 6 cm gap band, mutually exclusive, and never
holding at the start of a listed episode."""

import math

import numpy as np
import pytest

from csot_bench.episodes import lists
from csot_bench.tasks.base import (
    RELATION_DIRECTIONS,
    RELATION_GAP,
    RELATION_SECTOR,
    relation_holds_xy,
    table_radii,
)

RT, RR = 0.03, 0.025


def _at(relation, degrees, gap):
    dx, dy = RELATION_DIRECTIONS[relation]
    angle = math.atan2(dy, dx) + math.radians(degrees)
    d = RT + RR + gap
    return np.array([0.1, -0.05]) + d * np.array([math.cos(angle), math.sin(angle)]), np.array([0.1, -0.05])


@pytest.mark.parametrize("relation", list(RELATION_DIRECTIONS))
def test_sector_and_band_edges(relation):
    assert math.isclose(math.degrees(RELATION_SECTOR), 30.0) and math.isclose(RELATION_GAP, 0.06)
    for degrees, gap, holds in [
        (0.0, 0.0, True),
        (29.0, 0.03, True),
        (-29.0, 0.03, True),
        (31.0, 0.03, False),
        (-31.0, 0.03, False),
        (55.0, 0.005, False),
        (0.0, 0.059, True),
        (0.0, 0.061, False),
        (180.0, 0.03, False),
    ]:
        xy_i, xy_j = _at(relation, degrees, gap)
        assert relation_holds_xy(relation, xy_i, xy_j, RT, RR) == holds, (relation, degrees, gap)


def test_relations_are_mutually_exclusive():
    rng = np.random.default_rng(0)
    for _ in range(5000):
        xy_i = rng.uniform(-0.15, 0.15, 2)
        held = [r for r in RELATION_DIRECTIONS if relation_holds_xy(r, xy_i, (0.0, 0.0), RT, RR)]
        assert len(held) <= 1, (xy_i, held)


@pytest.mark.parametrize("suite,split,level", lists.all_lists(external=False))
def test_no_listed_start_is_already_in_its_relation(suite, split, level):
    for episode in lists.load_list(suite, split, level):
        if episode.task in ("place-beside", "push"):
            radii = table_radii(episode)
            t, r = episode.objects[0].xy, episode.objects[1].xy
            assert not relation_holds_xy(episode.relation, t, r, radii[0], radii[1]), episode.instruction
