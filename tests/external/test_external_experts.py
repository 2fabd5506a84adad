"""Experts of the external suites reach >= 80% success over fixed seeds on train and test splits.

The full table (every default task, train and test levels 1-3, 10 seeds) is slow; the fast test covers one task of
each kind. `python -m csot_bench.external.report` prints the figures for the README.
"""

import pytest

import csot_bench  # noqa: F401
from csot_bench.external.collect import ExternalDemoCollector, expert_success
from csot_bench.external.fetch_scene import TASK_CLASSES
from csot_bench.external.metaworld_scene import DEFAULT_TASKS

MW, FETCH = "CSOT/MetaWorld-Scene-v0", "CSOT/Fetch-Scene-v0"
SEEDS = range(10)


@pytest.mark.parametrize("env_id, task", [(MW, "push-v3"), (MW, "drawer-open-v3"), (FETCH, "push"), (FETCH, "pick-and-place")])
@pytest.mark.parametrize("split, level", [("train", 1), ("test", 3)])
def test_expert_success_fast(env_id, task, split, level):
    rate, _ = expert_success(env_id, task, split, level, range(5))
    assert rate >= 0.8, f"{task} {split} L{level}: {rate:.0%}"


@pytest.mark.slow
@pytest.mark.parametrize("env_id, task", [(MW, t) for t in DEFAULT_TASKS] + [(FETCH, t) for t in TASK_CLASSES])
@pytest.mark.parametrize("split, level", [("train", 1), ("test", 1), ("test", 2), ("test", 3)])
def test_expert_success_all(env_id, task, split, level):
    rate, _ = expert_success(env_id, task, split, level, SEEDS)
    assert rate >= 0.8, f"{task} {split} L{level}: {rate:.0%}"


def test_collector_records_a_successful_demo():
    collector = ExternalDemoCollector(FETCH, {"split": "test", "level": 2, "image_size": 64})
    demo = collector.collect("pick-and-place", 4)
    T = len(demo.actions)
    assert demo.success and demo.dones[-1] and demo.attrs["failure"] is None
    assert demo.actions.shape == (T, 4) and demo.obs["agentview_rgb"].shape == (T, 64, 64, 3)
    assert demo.obs["proprio"].shape == (T, 10) and demo.states.shape[0] == T
    again = collector.collect("pick-and-place", 4)
    assert (again.actions == demo.actions).all() and again.attrs["episode_spec"] == demo.attrs["episode_spec"]
    collector.close()
