"""Stack: put the target object on top of the reference block so that it rests there, upright."""

from __future__ import annotations

import numpy as np

from csot_bench.sim.state import TABLE, SimView
from csot_bench.tasks.base import REFERENCE, TARGET, Task, on_table


class Stack(Task):
    name = "stack"
    skill = "stack"
    relations = ("on",)
    reference = "base"
    templates = ("stack the {target} on the {reference}", "put the {target} on top of the {reference}",
                 "place the {target} on the {reference} to make a stack")
    max_steps = 200
    needs_stackable = True

    def success(self, view: SimView, relation: str | None, upright: bool) -> bool:
        offset = np.linalg.norm(view.pos(TARGET)[:2] - view.pos(REFERENCE)[:2])
        return (view.touching(TARGET, REFERENCE) and not view.touching(TARGET, TABLE)
                and offset < 0.6 * view.footprint[REFERENCE] and view.bottom(TARGET) > view.top(REFERENCE) - 0.01
                and on_table(view, REFERENCE) and self.released_and_settled(view, TARGET)
                and self.upright_ok(view, TARGET, True) and self.upright_ok(view, REFERENCE, True))
