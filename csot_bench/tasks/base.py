"""The task interface: instruction templates, what objects a task uses, its step limit and success predicate.

Object 0 of an episode is always the target and object 1 the reference (when the task has one); distractors follow.
Success predicates check contact and settling, never proximity alone: a placed object must rest on its support,
released by the gripper and no longer moving, so one dropped past the goal or hovering above it does not count.
Each predicate also reads the episode's past (`EpisodeLog`, started at reset and recorded every step): every object
the instruction does not ask to move (reference, receptacle, stack base, distractors) must still stand where it
was when something first touched it, within STAY_DISTANCE and STAY_ANGLE, and a push must keep the target on the
table all along. Until an object is first touched by anything but the table (the robot, the target, another
object) its rest pose follows it: an egg that tips over on its own at the start is not the agent's doing.
"""

from __future__ import annotations

import math

import numpy as np

from csot_bench.factors import pools
from csot_bench.sim.shapes import footprint
from csot_bench.sim.state import TABLE, SimView

TARGET, REFERENCE = 0, 1
UPRIGHT_TILT = np.deg2rad(25.0)
"""Largest tilt (rad) of an object whose category has an upright pose for it to count as placed upright."""
RELATION_DIRECTIONS = {"left of": (0.0, 1.0), "right of": (0.0, -1.0), "in front of": (1.0, 0.0), "behind": (-1.0, 0.0)}
"""Unit directions (x, y) of the spatial relations in the robot's frame (left = +y, front = +x)."""
RELATION_SECTOR = np.deg2rad(30.0)
"""Largest angle (rad) between the relation's direction and the reference-to-target direction on the table. The
four sectors (30 degrees either side of their axes) are 30 degrees apart, so at most one relation holds at a time."""
RELATION_GAP = 0.06
"""Largest free gap (m) between the footprint circles of the target and the reference for a relation to hold: their
centres at most r_target + r_reference + 6 cm apart (footprint radii of `table_radii`; the sampler rejects starts
where the relation holds, with the same function)."""
STAY_DISTANCE = 0.02
"""Largest displacement (m) of an object the instruction does not ask to move, from its rest pose."""
STAY_ANGLE = np.deg2rad(15.0)
"""Largest rotation (rad) of an object the instruction does not ask to move (not checked for round objects, which
roll: categories without an upright pose)."""
PUSH_MAX_HEIGHT = 0.02
"""Highest the target's lowest point may ever rise above the table during a push (m)."""
PUSH_MAX_AIRBORNE = 3
"""Most consecutive steps (at 20 Hz) the target may spend off the table during a push: without table contact and
its lowest point more than AIRBORNE_HEIGHT up (contacts of an object resting on the table can drop out a step)."""
AIRBORNE_HEIGHT = 0.005
"""Height (m) of the target's lowest point above which a step without table contact counts as airborne."""


def table_radii(episode) -> np.ndarray:
    """Footprint radius (m) of each object of `episode`, as the sampler spaces them (`csot_bench.sim.shapes`)."""
    return np.array([footprint(o.shape, o.size, o.scale) for o in episode.objects], dtype=np.float64)


def _round(obj) -> bool:
    table = {"distractor": pools.DISTRACTORS}.get(obj.role, pools.OBJECT_CATEGORIES)
    category = table.get(obj.category) or pools.RECEPTACLES.get(obj.category)
    return category is not None and not category.upright


class EpisodeLog:
    """What the success predicates need from an episode's past: every object's rest pose (its pose when anything
    but the table first touched it; until then its current pose) and footprint radius, the highest the target's
    lowest point has been, and its longest run of airborne steps.

    `start` at reset, `record` after every step (before the predicate); `to_dict`/`from_dict` carry it through a
    pickle.
    """

    def __init__(self, start_pos, start_quat, round_, radius, touched=None, max_bottom=0.0, airborne=0, max_airborne=0):
        self.start_pos = np.array(start_pos, dtype=np.float64).reshape(-1, 3)
        self.start_quat = np.array(start_quat, dtype=np.float64).reshape(-1, 4)
        self.round = np.array(round_, dtype=bool)
        self.touched = np.zeros(len(self.round), dtype=bool) if touched is None else np.array(touched, dtype=bool)
        self.radius = np.array(radius, dtype=np.float64)
        self.max_bottom, self.airborne, self.max_airborne = float(max_bottom), int(airborne), int(max_airborne)

    @classmethod
    def start(cls, view: SimView, episode) -> EpisodeLog:
        n = len(episode.objects)
        return cls(
            [view.pos(i) for i in range(n)],
            [view.quat(i) for i in range(n)],
            [_round(o) for o in episode.objects],
            table_radii(episode),
            max_bottom=view.bottom(TARGET),
        )

    def record(self, view: SimView) -> None:
        for i in range(len(self.touched)):
            if not self.touched[i]:
                if view.touching_only(i, (TABLE,)):
                    self.start_pos[i], self.start_quat[i] = view.pos(i), view.quat(i)
                else:
                    self.touched[i] = True
        bottom = view.bottom(TARGET)
        self.max_bottom = max(self.max_bottom, bottom)
        off = not view.touching(TARGET, TABLE) and bottom > AIRBORNE_HEIGHT
        self.airborne = self.airborne + 1 if off else 0
        self.max_airborne = max(self.max_airborne, self.airborne)

    def moved(self, view: SimView, i: int) -> bool:
        """Whether object `i` is more than STAY_DISTANCE or (unless round) STAY_ANGLE away from its rest pose."""
        p, p0 = view.pos(i), self.start_pos[i]
        if math.dist(p.tolist(), p0.tolist()) > STAY_DISTANCE:
            return True
        if self.round[i]:
            return False
        q, q0 = view.quat(i).tolist(), self.start_quat[i].tolist()
        cos_half = min(1.0, abs(sum(a * b for a, b in zip(q, q0))))
        return 2.0 * math.acos(cos_half) > STAY_ANGLE

    def others_stayed(self, view: SimView, moving: tuple[int, ...] = (TARGET,)) -> bool:
        """Every object but those in `moving` is still at its rest pose."""
        return not any(self.moved(view, i) for i in range(len(self.start_pos)) if i not in moving)

    def to_dict(self) -> dict:
        return {
            "start_pos": self.start_pos.tolist(),
            "start_quat": self.start_quat.tolist(),
            "round_": self.round.tolist(),
            "radius": self.radius.tolist(),
            "touched": self.touched.tolist(),
            "max_bottom": self.max_bottom,
            "airborne": self.airborne,
            "max_airborne": self.max_airborne,
        }

    @classmethod
    def from_dict(cls, data: dict) -> EpisodeLog:
        return cls(**data)


class Task:
    """Base class of the tasks; subclasses set the class attributes and implement `success`."""

    name: str = ""
    skill: str = ""
    """Skill of the Task axis (reach, lift, place, push, stack)."""
    relations: tuple[str | None, ...] = (None,)
    """Goal relations the task is instructed with."""
    reference: str | None = None
    """Kind of reference object: None, `receptacle` (sampled from RECEPTACLE_POOLS[relation]), `object` or `base`."""
    templates: tuple[str, ...] = ()
    """Instruction templates with `{target}`, `{reference}` and `{relation}` fields."""
    max_steps: int = 200
    """Step limit of an episode at 20 Hz."""
    needs_stackable: bool = False
    needs_pushable: bool = False

    def accepts(self, category) -> bool:
        """Whether a target of `category` (a `pools.Category`) suits this task."""
        return (category.stackable or not self.needs_stackable) and (category.pushable or not self.needs_pushable)

    def instruction(self, template: int, target: str, reference: str | None, relation: str | None) -> str:
        return self.templates[template].format(target=target, reference=reference, relation=relation)

    def start(self, view: SimView, episode) -> EpisodeLog:
        """The episode's log, at reset."""
        return EpisodeLog.start(view, episode)

    def success(self, view: SimView, relation: str | None, upright: bool, log: EpisodeLog) -> bool:
        """Whether the episode's goal holds now (`upright`: the target category has an upright pose; `log`: the
        episode's past, recorded up to this step)."""
        raise NotImplementedError

    @staticmethod
    def released_and_settled(view: SimView, i: int) -> bool:
        return not view.touching_gripper(i) and view.settled(i)

    @staticmethod
    def upright_ok(view: SimView, i: int, upright: bool) -> bool:
        return (not upright) or view.tilt(i) < UPRIGHT_TILT

    @staticmethod
    def touches_only(view: SimView, i: int, allowed: tuple[int, ...]) -> bool:
        """Object `i` touches no other object than those in `allowed` (the table and the gripper are not objects)."""
        return not any(view.touching(i, j) for j in range(len(view.scene.obj_bodies)) if j != i and j not in allowed)


def relation_holds(view: SimView, relation: str, log: EpisodeLog, i: int = TARGET, j: int = REFERENCE) -> bool:
    """Whether object `i` is `relation` object `j` on the table plane (see `relation_holds_xy`)."""
    return relation_holds_xy(relation, view.pos(i)[:2], view.pos(j)[:2], log.radius[i], log.radius[j])


def relation_holds_xy(relation: str, xy_i, xy_j, radius_i: float, radius_j: float) -> bool:
    """The spatial relation on table positions and footprint radii (the sampler checks starts with it too): the
    direction from `xy_j` to `xy_i` is within RELATION_SECTOR of the relation's direction and the centres are at
    most radius_i + radius_j + RELATION_GAP apart."""
    dx, dy = RELATION_DIRECTIONS[relation]
    ox, oy = float(xy_i[0]) - float(xy_j[0]), float(xy_i[1]) - float(xy_j[1])
    distance = math.hypot(ox, oy)
    along = ox * dx + oy * dy
    return 0.0 < distance <= radius_i + radius_j + RELATION_GAP and along >= distance * math.cos(RELATION_SECTOR)


def relation_goal(
    view: SimView, relation: str, i: int = TARGET, j: int = REFERENCE, gap: float = 0.03, episode=None
) -> np.ndarray:
    """A table position (x, y) for object `i` that satisfies `relation` with object `j` (used by the experts): on
    the relation's axis, `gap` beyond the scene's footprint radii; given the `episode`, also `gap` beyond the
    sampler's radii (`table_radii`) but at least 1 cm inside the predicate's band."""
    distance = view.footprint[i] + view.footprint[j] + gap
    if episode is not None:
        radii = table_radii(episode)
        band = radii[i] + radii[j]
        distance = min(max(distance, band + gap), band + RELATION_GAP - 0.01)
    direction = np.asarray(RELATION_DIRECTIONS[relation])
    return view.pos(j)[:2] + direction * distance


def on_table(view: SimView, i: int) -> bool:
    return view.touching(i, TABLE) and view.bottom(i) < 0.01
