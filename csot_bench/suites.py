"""The suites of CSOT-Bench, in one table: what each suite is, keyed by its name on the command line.

A `Suite` names its gymnasium id and entry point, the axes its test split shifts, its tasks, its released
episode lists, the demo collector that records its experts and its action size. `import csot_bench` fills the
table with the four core suites (`csot_bench.envs.registration`) and the external ones built on other simulator
packages (`csot_bench.external.registration`: Meta-World and Fetch under the Scene axis); `register_suite` also
registers the suite's gymnasium id.

    from csot_bench.suites import get_suite, suite_names
    suite_names(external=False)                  # ('scene', 'object', 'task', 'compound')
    suite = get_suite("task")
    suite.tasks("test", 2)                       # the tasks of the Task axis's level-2 test split
    env = suite.make("test", level=2, obs_mode="state")
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import register, registry


@dataclass(frozen=True)
class Suite:
    """One suite."""

    name: str
    """Name on the command line (`--suite NAME`)."""
    env_id: str
    """Registered gymnasium id."""
    entry_point: str
    """`module:Class` of its env; the module (and its simulator package) is imported only when an env is made."""
    max_episode_steps: int
    """Step limit of the registered id: the longest task horizon (each episode also ends at its own `max_steps`)."""
    axes: tuple[str, ...]
    """Axes (scene, object, task) its test split shifts."""
    tasks: Callable[[str, int], tuple[str, ...]]
    """`tasks(split, level)`: the tasks its split has at a shift severity, in a fixed order."""
    store: Any
    """Its released episode lists, a `csot_bench.episodes.store.ListStore` (`csot_bench.episodes.lists` reads it)."""
    list_seed: tuple[int, ...]
    """Leading entropy of the seeds its episode lists are drawn with."""
    episodes_per_task: int
    """Fewest episodes of each task in each of its lists (`list_episodes_per_task` may draw more)."""
    collector: str
    """`module:Class` of its demo collector (the `DemoCollector` interface)."""
    action_dim: int
    """Size of its action vector."""
    title: str
    """Its name in tables and plots."""
    external: bool = False
    """Built on another simulator package (its actions are native, not the 7-D CSOT action)."""
    min_list_episodes: int = 0
    """Fewest episodes of each of its lists: a list with few tasks draws more of each (`list_episodes_per_task`)."""
    kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments registered with the id (the defaults of `gymnasium.make`)."""

    def list_episodes_per_task(self, split: str, level: int) -> int:
        """Episodes of each task in the list of (`split`, `level`): `max(episodes_per_task, ceil(min_list_episodes
        / number of tasks the list has))`, so every list holds at least `min_list_episodes` episodes."""
        n_tasks = len(self.tasks(split, level if split == "test" else 1))
        return max(self.episodes_per_task, -(-self.min_list_episodes // max(n_tasks, 1)))

    def make(self, split: str, **kwargs) -> gym.Env:
        """`gymnasium.make` of its env on `split` (one env serves every level of a split's lists)."""
        return gym.make(self.env_id, split=split, **kwargs)

    def check_action_fit(self, action_dim: int) -> None:
        """Raise ValueError, saying why, when an agent's action size does not fit this external suite's native
        action space (or the suite is not an external one)."""
        if not self.external:
            raise ValueError(f"unknown external suite {self.name!r}; valid: {list(suite_names(external=True))}")
        if int(action_dim) != self.action_dim:
            raise ValueError(
                f"the agent acts in {action_dim}-D but {self.name} ({self.env_id}) keeps its simulator's native "
                f"{self.action_dim}-D action space (end-effector displacement x, y, z + gripper); this agent cannot "
                f"be evaluated on it (the core suites' 7-D end-effector deltas include a rotation these robots do not "
                f"take)"
            )


SUITES: dict[str, Suite] = {}
"""Name -> suite, in the order of registration (the core suites first)."""


def register_suite(suite: Suite) -> Suite:
    """Add `suite` to the table and register its gymnasium id (an id registered already is left as it is)."""
    if suite.name in SUITES:
        raise ValueError(f"suite {suite.name!r} is registered already")
    SUITES[suite.name] = suite
    if suite.env_id not in registry:
        register(
            id=suite.env_id,
            entry_point=suite.entry_point,
            max_episode_steps=suite.max_episode_steps,
            kwargs=dict(suite.kwargs),
        )
    return suite


def get_suite(name: str) -> Suite:
    """The suite called `name`; ValueError naming the valid ones."""
    if name not in SUITES:
        raise ValueError(f"unknown suite {name!r}; valid: {sorted(SUITES)}")
    return SUITES[name]


def suite_names(external: bool | None = None) -> tuple[str, ...]:
    """Names of the suites in registration order: every one, or only the external (True) or core (False) ones."""
    return tuple(name for name, suite in SUITES.items() if external is None or suite.external == external)
