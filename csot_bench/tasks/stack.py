"""Stack: put the target object on top of the reference block so that it rests there, upright.

The base is not asked to move and must not: it still stands on the table at its rest pose, within 2 cm and 15
degrees (`EpisodeLog.others_stayed`), so sliding the base under the target or carrying it elsewhere first does not
count. The target rests on the base's top alone (touching no table and no other object), its centre within 0.6 of
the base's footprint radius of the base's axis, both upright, released and settled; the distractors stay put too.
"""

from __future__ import annotations

import math

from csot_bench.sim.state import TABLE, SimView
from csot_bench.tasks.base import REFERENCE, TARGET, EpisodeLog, Task, on_table


class Stack(Task):
    name = "stack"
    skill = "stack"
    relations = ("on",)
    reference = "base"
    templates = (
        "stack the {target} on the {reference}",
        "put the {target} on top of the {reference}",
        "place the {target} on the {reference} to make a stack",
    )
    max_steps = 200
    needs_stackable = True

    def success(self, view: SimView, relation: str | None, upright: bool, log: EpisodeLog) -> bool:
        t, r = view.pos(TARGET), view.pos(REFERENCE)
        offset = math.hypot(float(t[0] - r[0]), float(t[1] - r[1]))
        return (
            view.touching(TARGET, REFERENCE)
            and not view.touching(TARGET, TABLE)
            and self.touches_only(view, TARGET, (REFERENCE,))
            and offset < 0.6 * view.footprint[REFERENCE]
            and view.bottom(TARGET) > view.top(REFERENCE) - 0.01
            and on_table(view, REFERENCE)
            and self.released_and_settled(view, TARGET)
            and self.upright_ok(view, TARGET, True)
            and self.upright_ok(view, REFERENCE, True)
            and log.others_stayed(view)
        )
