"""Push: slide the target along the table until it is in the instructed relation to the reference object.

The relation is `relation_holds_xy`'s: the target's centre within 30 degrees of the relation's direction from the
reference's centre and at most r_target + r_reference + 6 cm from it. A push keeps the target on the table: over the
whole episode its lowest point never rises more than PUSH_MAX_HEIGHT (2 cm) and it never spends more than
PUSH_MAX_AIRBORNE (3) consecutive steps without table contact, so picking it up and setting it down is no push.
At the end it rests on the table, not grasped, settled and upright where it has an upright pose; the reference and
the distractors are still at their rest poses (within 2 cm and 15 degrees).

The target starts on any side of the reference (its bearing uniform on the circle, as in place-beside), so a push
may have to go around the reference: `max_steps` (400 steps, 20 s at 20 Hz) leaves room for a half turn of legs (about 50 steps each).
"""

from __future__ import annotations

from csot_bench.factors.pools import SPATIAL_RELATIONS
from csot_bench.sim.state import SimView
from csot_bench.tasks.base import (
    PUSH_MAX_AIRBORNE,
    PUSH_MAX_HEIGHT,
    TARGET,
    EpisodeLog,
    Task,
    on_table,
    relation_holds,
)


class Push(Task):
    name = "push"
    skill = "push"
    relations = SPATIAL_RELATIONS
    reference = "object"
    templates = (
        "push the {target} {relation} the {reference}",
        "slide the {target} {relation} the {reference}",
        "push the {target} until it is {relation} the {reference}",
    )
    max_steps = 400
    needs_pushable = True

    def success(self, view: SimView, relation: str | None, upright: bool, log: EpisodeLog) -> bool:
        return (
            log.max_bottom <= PUSH_MAX_HEIGHT
            and log.max_airborne <= PUSH_MAX_AIRBORNE
            and relation_holds(view, relation, log)
            and on_table(view, TARGET)
            and not view.grasped(TARGET)
            and view.settled(TARGET)
            and self.upright_ok(view, TARGET, upright)
            and log.others_stayed(view)
        )
