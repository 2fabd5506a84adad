"""Push: slide the target along the table until it is in the instructed relation to the reference object."""

from __future__ import annotations

from csot_bench.factors.pools import SPATIAL_RELATIONS
from csot_bench.sim.state import SimView
from csot_bench.tasks.base import TARGET, Task, on_table, relation_holds


class Push(Task):
    name = "push"
    skill = "push"
    relations = SPATIAL_RELATIONS
    reference = "object"
    templates = ("push the {target} {relation} the {reference}", "slide the {target} {relation} the {reference}",
                 "push the {target} until it is {relation} the {reference}")
    max_steps = 160
    needs_pushable = True

    def success(self, view: SimView, relation: str | None, upright: bool) -> bool:
        return (relation_holds(view, relation) and on_table(view, TARGET) and not view.grasped(TARGET)
                and view.settled(TARGET) and self.upright_ok(view, TARGET, upright))
