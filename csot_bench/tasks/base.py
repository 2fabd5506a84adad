"""The task interface: instruction templates, what objects a task uses, its step limit and success predicate.

Object 0 of an episode is always the target and object 1 the reference (when the task has one); distractors follow.
Success predicates check contact and settling, never proximity alone: a placed object must rest on its support,
released by the gripper and no longer moving, so one dropped past the goal or hovering above it does not count.
"""

from __future__ import annotations

import numpy as np

from csot_bench.sim.state import TABLE, SimView

TARGET, REFERENCE = 0, 1
UPRIGHT_TILT = np.deg2rad(25.0)
"""Largest tilt (rad) of an object whose category has an upright pose for it to count as placed upright."""
RELATION_DIRECTIONS = {"left of": (0.0, 1.0), "right of": (0.0, -1.0), "in front of": (1.0, 0.0), "behind": (-1.0, 0.0)}
"""Unit directions (x, y) of the spatial relations in the robot's frame (left = +y, front = +x)."""
RELATION_GAP = 0.07
"""Largest free gap (m) between the target and the reference for a spatial relation to hold."""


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

    def success(self, view: SimView, relation: str | None, upright: bool) -> bool:
        """Whether the episode's goal holds now (`upright`: the target category has an upright pose)."""
        raise NotImplementedError

    @staticmethod
    def released_and_settled(view: SimView, i: int) -> bool:
        return not view.touching_gripper(i) and view.settled(i)

    @staticmethod
    def upright_ok(view: SimView, i: int, upright: bool) -> bool:
        return (not upright) or view.tilt(i) < UPRIGHT_TILT


def relation_holds(view: SimView, relation: str, i: int = TARGET, j: int = REFERENCE) -> bool:
    """Whether object `i` is `relation` object `j` on the table plane, within RELATION_GAP and roughly in line."""
    return relation_holds_xy(relation, view.pos(i)[:2], view.pos(j)[:2], view.footprint[i], view.footprint[j])


def relation_holds_xy(relation: str, xy_i, xy_j, radius_i: float, radius_j: float) -> bool:
    """The spatial relation on table positions and footprint radii (the sampler checks starts with it too)."""
    direction = np.asarray(RELATION_DIRECTIONS[relation])
    offset = np.asarray(xy_i) - np.asarray(xy_j)
    along = float(offset @ direction)
    lateral = abs(float(offset @ np.array([-direction[1], direction[0]])))
    contact_gap = radius_i + radius_j
    return 0.5 * contact_gap <= along <= contact_gap + RELATION_GAP and lateral <= max(radius_j, 0.05)


def relation_goal(view: SimView, relation: str, i: int = TARGET, j: int = REFERENCE, gap: float = 0.03) -> np.ndarray:
    """A table position (x, y) for object `i` that satisfies `relation` with object `j` (used by the experts)."""
    direction = np.asarray(RELATION_DIRECTIONS[relation])
    return view.pos(j)[:2] + direction * (view.footprint[i] + view.footprint[j] + gap)


def on_table(view: SimView, i: int) -> bool:
    return view.touching(i, TABLE) and view.bottom(i) < 0.01
