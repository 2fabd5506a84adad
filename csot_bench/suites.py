"""Every suite name the command-line tools accept: its env id, its tasks and the demo collector for it.

The core suites (`csot_bench.envs`) and the external ones (`csot_bench.external`: Meta-World and Fetch under the
Scene axis) are listed here once, so `csot-generate`, `csot-eval` and the tests look suites up in one place.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from csot_bench.envs.registration import SUITE_IDS
from csot_bench.external.registration import ENTRY_POINTS, EXTERNAL_SUITE_IDS


@dataclass(frozen=True)
class SuiteInfo:
    """One suite."""

    name: str
    """Name on the command line (`--suite NAME`)."""
    env_id: str
    """Registered gymnasium id."""
    collector: str
    """`module:Class` of its demo collector (the `DemoCollector` interface)."""
    external: bool
    """Built on another simulator package (its actions are native, not the 7-D CSOT action)."""


SUITES: dict[str, SuiteInfo] = {
    **{n: SuiteInfo(n, i, "csot_bench.experts.collect:DemoCollector", False) for n, i in SUITE_IDS.items()},
    **{n: SuiteInfo(n, i, "csot_bench.external.collect:ExternalDemoCollector", True) for n, i in EXTERNAL_SUITE_IDS.items()},
}


def suite_info(name: str) -> SuiteInfo:
    if name not in SUITES:
        raise ValueError(f"unknown suite {name!r}; valid: {sorted(SUITES)}")
    return SUITES[name]


def suite_tasks(name: str, split: str, level: int) -> list[str]:
    """Tasks of a suite's split at a level (external suites: their default task set)."""
    info = suite_info(name)
    if not info.external:
        from csot_bench.episodes.sampler import suite_tasks as sampler_tasks

        return list(sampler_tasks(name, split, level))
    module, _, cls = ENTRY_POINTS[name].partition(":")
    return list(getattr(importlib.import_module(module), cls).DEFAULT_TASKS)
