"""The four core suites (Scene, Object, Task, Compound): their entries in `csot_bench.suites`, which also
registers their ids `CSOT/Scene-v0`, `CSOT/Object-v0`, `CSOT/Task-v0` and `CSOT/Compound-v0`."""

from __future__ import annotations

import functools

from csot_bench.episodes.lists import EPISODE_LIST_VERSION, LIST_DIR
from csot_bench.episodes.store import ListStore
from csot_bench.factors import pools
from csot_bench.labels import ACTION_DIM
from csot_bench.spec import EpisodeSpec
from csot_bench.suites import Suite, register_suite

MAX_EPISODE_STEPS = 400
"""The longest task step limit (push's; a test keeps the two equal); each episode also ends at its own task's limit
(`EpisodeSpec.max_steps`)."""
LIST_SEED = 20261212
"""Seed of the core suites' episode lists (with the suite's position in the table)."""
EPISODES_PER_TASK = 10
"""Fewest episodes of each task in each core list."""
MIN_LIST_EPISODES = 100
"""Fewest episodes of each core list: its tasks get ceil(100 / number of tasks) each when that is more than
EPISODES_PER_TASK (a list with 2 tasks has 50 of each), so every per-list success rate has a 95% Wilson interval
of at most +-10 points at 50% success."""

_LISTS = ListStore(LIST_DIR, EpisodeSpec.from_dict, f"episode lists {EPISODE_LIST_VERSION}")


def _split_tasks(axes: tuple[str, ...], split: str, level: int) -> tuple[str, ...]:
    """Tasks a core suite's split can draw (the Task axis at test time only has tasks with held-out combinations)."""
    from csot_bench.tasks import TASKS  # the task table loads MuJoCo: not at `import csot_bench`

    if split == "train" or "task" not in axes:
        return tuple(TASKS)
    held = pools.TASK_HELD_OUT[level]
    if level == 1:
        names = {t for t, _ in held["skill_object"]}
    elif level == 2:
        names = {t for t, _ in held["skill_relation"]}
    else:
        names = {t.name for t in TASKS.values() if set(held["relation"]) & set(t.relations)}
    return tuple(t for t in TASKS if t in names)


_CORE = (
    ("scene", "CSOT/Scene-v0", ("scene",), "Scene"),
    ("object", "CSOT/Object-v0", ("object",), "Object"),
    ("task", "CSOT/Task-v0", ("task",), "Task"),
    ("compound", "CSOT/Compound-v0", ("scene", "object", "task"), "Compound"),
)
"""(name, env id, shifted axes, title) of each core suite; the position seeds its lists, so it is fixed."""

for _index, (_name, _env_id, _axes, _title) in enumerate(_CORE):
    register_suite(
        Suite(
            name=_name,
            env_id=_env_id,
            entry_point="csot_bench.envs.suite:SuiteEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            axes=_axes,
            tasks=functools.partial(_split_tasks, _axes),
            store=_LISTS,
            list_seed=(LIST_SEED, _index),
            episodes_per_task=EPISODES_PER_TASK,
            min_list_episodes=MIN_LIST_EPISODES,
            collector="csot_bench.experts.collect:DemoCollector",
            action_dim=ACTION_DIM,
            title=_title,
            kwargs={"suite": _name, "split": "train"},
        )
    )
