"""Place tasks: put the target on a flat receptacle, into a walled one, or beside a reference object.

In all three the receptacle or reference object and the distractors are not asked to move: each is still at its rest
pose, within 2 cm and 15 degrees (`EpisodeLog.others_stayed`), so carrying the plate under the object or
moving the reference next to it does not count. The target ends released and settled.
- place-on: the target rests on the receptacle alone (touching neither the table nor another object), its centre
  inside the receptacle's footprint by 1 cm, upright where it has an upright pose.
- place-in: the target rests inside the receptacle alone (touching neither the table nor another object), its centre
  inside the footprint by 8 mm and below the rim, upright where it has an upright pose (not lying on its side).
- place-beside: the target rests on the table in the instructed relation (`relation_holds_xy`: within 30 degrees of
  the relation's direction, centres at most r_target + r_reference + 6 cm apart), upright where it has an upright
  pose.
"""

from __future__ import annotations

from csot_bench.factors.pools import SPATIAL_RELATIONS
from csot_bench.sim.state import TABLE, SimView
from csot_bench.tasks.base import REFERENCE, TARGET, EpisodeLog, Task, on_table, relation_holds


def _inside_footprint(view: SimView, margin: float) -> bool:
    """Target centre within the reference's footprint (in the reference's yaw frame), shrunk by `margin`."""
    scene = view.scene
    half = scene.half_xy[REFERENCE]
    rot = view.data.xmat[scene.obj_bodies[REFERENCE]].reshape(3, 3)
    dx, dy = (float(v) for v in view.pos(TARGET)[:2] - view.pos(REFERENCE)[:2])
    local = (rot[0, 0] * dx + rot[1, 0] * dy, rot[0, 1] * dx + rot[1, 1] * dy)
    return abs(local[0]) <= half[0] - margin and abs(local[1]) <= half[1] - margin


def _rests_on_reference_alone(task: Task, view: SimView) -> bool:
    return (
        view.touching(TARGET, REFERENCE)
        and not view.touching(TARGET, TABLE)
        and task.touches_only(view, TARGET, (REFERENCE,))
    )


class PlaceOn(Task):
    name = "place-on"
    skill = "place"
    relations = ("on",)
    reference = "receptacle"
    templates = (
        "put the {target} on the {reference}",
        "place the {target} onto the {reference}",
        "set the {target} down on the {reference}",
    )
    max_steps = 200

    def success(self, view: SimView, relation: str | None, upright: bool, log: EpisodeLog) -> bool:
        return (
            _rests_on_reference_alone(self, view)
            and _inside_footprint(view, margin=0.01)
            and self.released_and_settled(view, TARGET)
            and self.upright_ok(view, TARGET, upright)
            and log.others_stayed(view)
        )


class PlaceIn(Task):
    name = "place-in"
    skill = "place"
    relations = ("inside",)
    reference = "receptacle"
    templates = (
        "put the {target} in the {reference}",
        "place the {target} inside the {reference}",
        "drop the {target} into the {reference}",
    )
    max_steps = 200

    def success(self, view: SimView, relation: str | None, upright: bool, log: EpisodeLog) -> bool:
        return (
            _rests_on_reference_alone(self, view)
            and _inside_footprint(view, margin=0.008)
            and view.pos(TARGET)[2] < view.top(REFERENCE)
            and self.released_and_settled(view, TARGET)
            and self.upright_ok(view, TARGET, upright)
            and log.others_stayed(view)
        )


class PlaceBeside(Task):
    name = "place-beside"
    skill = "place"
    relations = SPATIAL_RELATIONS
    reference = "object"
    templates = (
        "put the {target} {relation} the {reference}",
        "place the {target} {relation} the {reference}",
        "pick up the {target} and set it down {relation} the {reference}",
    )
    max_steps = 200

    def success(self, view: SimView, relation: str | None, upright: bool, log: EpisodeLog) -> bool:
        return (
            relation_holds(view, relation, log)
            and on_table(view, TARGET)
            and self.released_and_settled(view, TARGET)
            and self.upright_ok(view, TARGET, upright)
            and log.others_stayed(view)
        )
