"""The tasks of CSOT-Bench, in a table keyed by name (the experts use the same keys)."""

from csot_bench.tasks.base import Task
from csot_bench.tasks.lift import Lift
from csot_bench.tasks.place import PlaceBeside, PlaceIn, PlaceOn
from csot_bench.tasks.push import Push
from csot_bench.tasks.reach import Reach
from csot_bench.tasks.stack import Stack

TASKS: dict[str, Task] = {t.name: t for t in (Reach(), Lift(), PlaceOn(), PlaceIn(), PlaceBeside(), Push(), Stack())}
"""Task name -> task, in the order the suites list them."""

__all__ = ["TASKS", "Task"]
