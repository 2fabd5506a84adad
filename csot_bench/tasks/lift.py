"""Lift: grasp the target object and hold it at least LIFT_HEIGHT above the table."""

from __future__ import annotations

from csot_bench.sim.state import TABLE, SimView
from csot_bench.tasks.base import TARGET, Task

LIFT_HEIGHT = 0.08
"""Height (m) of the object's lowest point above the table for a lift to count."""


class Lift(Task):
    name = "lift"
    skill = "lift"
    templates = ("pick up the {target}", "lift the {target}", "grasp the {target} and lift it up")
    max_steps = 120

    def success(self, view: SimView, relation: str | None, upright: bool) -> bool:
        return (view.grasped(TARGET) and not view.touching(TARGET, TABLE) and view.bottom(TARGET) > LIFT_HEIGHT
                and view.settled(TARGET, lin=0.05, ang=1.0))
