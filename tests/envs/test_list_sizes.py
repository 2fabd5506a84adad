"""Every evaluation list is long enough for its per-list success rate to be reported with a 95% Wilson interval
of at most +-10 points at 50% success."""

import collections
import math

import pytest

from csot_bench.episodes import lists
from csot_bench.eval.stats import wilson
from csot_bench.suites import get_suite

MIN_EPISODES = 97
"""Smallest n with 1.96 * sqrt(0.25 / n) <= 0.10 (the normal interval; Wilson's is a little narrower)."""


def _half_width(n: int) -> float:
    """Half-width of the 95% Wilson interval of a 50% success rate over n episodes."""
    lo, hi = wilson(n / 2, n)
    return (hi - lo) / 2


def test_min_episodes_gives_a_ten_point_wilson_interval():
    assert _half_width(MIN_EPISODES) <= 0.10


@pytest.mark.parametrize("suite,split,level", lists.all_lists())
def test_every_list_size_gives_a_ten_point_interval(suite, split, level):
    entry = get_suite(suite)
    n_tasks = len(entry.tasks(split, max(level, 1)))
    per_task = entry.list_episodes_per_task(split, level)
    assert per_task >= entry.episodes_per_task
    n = per_task * n_tasks
    assert n >= MIN_EPISODES and _half_width(n) <= 0.10, (suite, split, level, n)
    assert per_task == max(entry.episodes_per_task, math.ceil(entry.min_list_episodes / n_tasks))


@pytest.mark.parametrize("suite,split,level", lists.all_lists(external=False))
def test_drawn_core_lists_have_the_size_rule(suite, split, level):
    episodes = lists.draw_list(suite, split, level)
    entry = get_suite(suite)
    assert len(episodes) >= MIN_EPISODES and _half_width(len(episodes)) <= 0.10
    counts = collections.Counter(e.task for e in episodes)
    assert set(counts.values()) == {entry.list_episodes_per_task(split, level)}
