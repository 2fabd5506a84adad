"""Lift: grasp the target object and hold it at least LIFT_HEIGHT above the table.

A lift is a grasp: the target is pinched between the finger pads (each finger presses on it along the closing axis,
its centre between them), so an object balanced on top of closed fingers or pressed against one finger's outside
does not count. It hangs in the gripper alone, touching neither the table nor another object (held up but resting
on a block is not lifted), and every other object is still at its rest pose (`EpisodeLog.others_stayed`).
"""

from __future__ import annotations

from csot_bench.sim.state import TABLE, SimView
from csot_bench.tasks.base import TARGET, EpisodeLog, Task

LIFT_HEIGHT = 0.08
"""Height (m) of the object's lowest point above the table for a lift to count."""


class Lift(Task):
    name = "lift"
    skill = "lift"
    templates = ("pick up the {target}", "lift the {target}", "grasp the {target} and lift it up")
    max_steps = 120

    def success(self, view: SimView, relation: str | None, upright: bool, log: EpisodeLog) -> bool:
        return (
            view.pinched(TARGET)
            and not view.touching(TARGET, TABLE)
            and self.touches_only(view, TARGET, ())
            and view.bottom(TARGET) > LIFT_HEIGHT
            and view.settled(TARGET, lin=0.05, ang=1.0)
            and log.others_stayed(view)
        )
