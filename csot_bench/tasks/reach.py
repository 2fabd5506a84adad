"""Reach: touch the target object with the gripper and hold still, without knocking it over."""

from __future__ import annotations

from csot_bench.sim.state import SimView
from csot_bench.tasks.base import TARGET, Task, on_table


class Reach(Task):
    name = "reach"
    skill = "reach"
    templates = ("touch the {target}", "reach for the {target} and touch it", "move the gripper to the {target}")
    max_steps = 80

    def success(self, view: SimView, relation: str | None, upright: bool) -> bool:
        return (view.touching_gripper(TARGET) and view.ee_speed() < 0.05 and on_table(view, TARGET)
                and self.upright_ok(view, TARGET, upright))
