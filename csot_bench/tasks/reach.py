"""Reach: touch the target object with the gripper and hold still, without moving or knocking it over.

The touch is by the hand or the fingers (an arm link does not count). The target still stands upright on the table
within 2 cm and 15 degrees of its rest pose (where it stood when first touched), and so does every other object
(`EpisodeLog.others_stayed`, with nothing asked to move).
"""

from __future__ import annotations

from csot_bench.sim.state import SimView
from csot_bench.tasks.base import TARGET, EpisodeLog, Task, on_table


class Reach(Task):
    name = "reach"
    skill = "reach"
    templates = ("touch the {target}", "reach for the {target} and touch it", "move the gripper to the {target}")
    max_steps = 80

    def success(self, view: SimView, relation: str | None, upright: bool, log: EpisodeLog) -> bool:
        return (
            view.touching_gripper(TARGET)
            and view.ee_speed() < 0.05
            and on_table(view, TARGET)
            and self.upright_ok(view, TARGET, upright)
            and log.others_stayed(view, moving=())
        )
