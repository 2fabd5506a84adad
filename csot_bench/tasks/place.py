"""Place tasks: put the target on a flat receptacle, into a walled one, or beside a reference object."""

from __future__ import annotations

import numpy as np

from csot_bench.factors.pools import SPATIAL_RELATIONS
from csot_bench.sim.state import TABLE, SimView
from csot_bench.tasks.base import REFERENCE, TARGET, Task, on_table, relation_holds


def _inside_footprint(view: SimView, margin: float) -> bool:
    """Target centre within the reference's footprint (in the reference's yaw frame), shrunk by `margin`."""
    scene = view.scene
    half = scene.half_xy[REFERENCE]
    rot = view.data.xmat[scene.obj_bodies[REFERENCE]].reshape(3, 3)[:2, :2]
    local = rot.T @ (view.pos(TARGET)[:2] - view.pos(REFERENCE)[:2])
    return bool(np.all(np.abs(local) <= half - margin))


class PlaceOn(Task):
    name = "place-on"
    skill = "place"
    relations = ("on",)
    reference = "receptacle"
    templates = ("put the {target} on the {reference}", "place the {target} onto the {reference}",
                 "set the {target} down on the {reference}")
    max_steps = 200

    def success(self, view: SimView, relation: str | None, upright: bool) -> bool:
        return (view.touching(TARGET, REFERENCE) and not view.touching(TARGET, TABLE)
                and _inside_footprint(view, margin=0.01) and self.released_and_settled(view, TARGET)
                and self.upright_ok(view, TARGET, upright))


class PlaceIn(Task):
    name = "place-in"
    skill = "place"
    relations = ("inside",)
    reference = "receptacle"
    templates = ("put the {target} in the {reference}", "place the {target} inside the {reference}",
                 "drop the {target} into the {reference}")
    max_steps = 200

    def success(self, view: SimView, relation: str | None, upright: bool) -> bool:
        rim = view.top(REFERENCE)
        return (view.touching(TARGET, REFERENCE) and not view.touching(TARGET, TABLE)
                and _inside_footprint(view, margin=0.008) and view.pos(TARGET)[2] < rim
                and self.released_and_settled(view, TARGET))


class PlaceBeside(Task):
    name = "place-beside"
    skill = "place"
    relations = SPATIAL_RELATIONS
    reference = "object"
    templates = ("put the {target} {relation} the {reference}", "place the {target} {relation} the {reference}",
                 "pick up the {target} and set it down {relation} the {reference}")
    max_steps = 200

    def success(self, view: SimView, relation: str | None, upright: bool) -> bool:
        return (relation_holds(view, relation) and on_table(view, TARGET) and self.released_and_settled(view, TARGET)
                and self.upright_ok(view, TARGET, upright))
