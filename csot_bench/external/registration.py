"""The external suites: their entries in `csot_bench.suites`, which also registers their ids
`CSOT/MetaWorld-Scene-v0` and `CSOT/Fetch-Scene-v0`.

`import csot_bench` runs this module. The envs import metaworld and gymnasium-robotics (the optional extra
`external`) only when made, so registering them costs nothing without those packages.
"""

from __future__ import annotations

import functools
import importlib
import os

from csot_bench.episodes.store import ListStore
from csot_bench.suites import Suite, register_suite

EXTERNAL_LIST_VERSION = "v1"
"""Version of the external suites' episode lists."""
EXTERNAL_LIST_DIR = os.path.join(os.path.dirname(__file__), "lists", EXTERNAL_LIST_VERSION)
"""Folder of the external suites' lists: one JSON file per (suite, split, level) and their MANIFEST.json."""
EXTERNAL_LIST_SEED = 20261207
"""Seed of the external suites' episode lists (with the suite's position among them)."""
MIN_LIST_EPISODES = 100
"""Fewest episodes of each external list: a suite whose per-task size gives fewer draws ceil(100 / number of
tasks) of each task (a 95% Wilson interval of at most +-10 points at 50% success per list)."""
NATIVE_ACTION_DIM = 4
"""Native action size of both external suites (end-effector displacement x, y, z + gripper)."""


def _parse_episode(data: dict):
    """An `ExternalEpisode` from its stored dict (imported here: the scene factors load MuJoCo)."""
    from csot_bench.external.episode import ExternalEpisode

    return ExternalEpisode.from_dict(data)


_LISTS = ListStore(EXTERNAL_LIST_DIR, _parse_episode, f"external episode lists {EXTERNAL_LIST_VERSION}")


def _default_tasks(entry_point: str, split: str, level: int) -> tuple[str, ...]:
    """The env class's default task set (the same for every split and level)."""
    module, _, cls = entry_point.partition(":")
    return tuple(getattr(importlib.import_module(module), cls).DEFAULT_TASKS)


_EXTERNAL = (
    (
        "metaworld-scene",
        "CSOT/MetaWorld-Scene-v0",
        "csot_bench.external.metaworld_scene:MetaWorldSceneEnv",
        500,
        5,
        "Meta-World Scene",
    ),
    ("fetch-scene", "CSOT/Fetch-Scene-v0", "csot_bench.external.fetch_scene:FetchSceneEnv", 100, 10, "Fetch Scene"),
)
"""(name, env id, entry point, longest task horizon, fewest episodes per task in a list, title) of each external suite;
the position seeds its lists, so it is fixed."""

for _index, (_name, _env_id, _entry_point, _max_steps, _per_task, _title) in enumerate(_EXTERNAL):
    register_suite(
        Suite(
            name=_name,
            env_id=_env_id,
            entry_point=_entry_point,
            max_episode_steps=_max_steps,
            axes=("scene",),
            tasks=functools.partial(_default_tasks, _entry_point),
            store=_LISTS,
            list_seed=(EXTERNAL_LIST_SEED, _index),
            episodes_per_task=_per_task,
            min_list_episodes=MIN_LIST_EPISODES,
            collector="csot_bench.external.collect:ExternalDemoCollector",
            action_dim=NATIVE_ACTION_DIM,
            title=_title,
            external=True,
            kwargs={"split": "train"},
        )
    )
