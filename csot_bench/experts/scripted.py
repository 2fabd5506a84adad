"""Scripted experts, one per task, kept in a table keyed by task name (`EXPERTS`, like Meta-World's policy map).

Each expert is a small phase machine over privileged state: approach above the target, descend, close, lift,
carry, lower, release, retreat (pick-and-place family), or line up behind the target and push it along the line to
its goal, re-aiming every step (push), or descend onto the target's top (reach). A per-episode `rng` perturbs
heights, offsets and speed a little so demonstrations are diverse.
"""

from __future__ import annotations

import numpy as np

from csot_bench.experts.motion import (
    CLOSED,
    OPEN,
    ee_yaw,
    grasp_width,
    grasp_yaw,
    half_extent_along,
    servo,
    wrap,
)
from csot_bench.sim import smallmath
from csot_bench.sim.state import SimView
from csot_bench.tasks.base import REFERENCE, TARGET, relation_goal

FINGER_CLEARANCE = 0.013
"""Height (m) of the grip site above a support that keeps the fingertips (0.9 cm below the site) off it."""
PALM_CLEARANCE = 0.027
"""Depth (m) below an object's top the grip site may reach before the palm (3.1 cm above the site) touches it."""
HAND_HALF_WIDTH = 0.1
"""Half the width (m) of the hand along the fingers' closing axis, above the fingers."""


class Expert:
    """Base class: `act(view, episode)` returns the next 7-D action."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.phase, self.timer = 0, 0
        self.speed = float(rng.uniform(0.75, 1.0))
        self.jitter = rng.uniform(-0.004, 0.004, size=3)
        self.lift_extra = float(rng.uniform(0.0, 0.03))

    def next_phase(self) -> None:
        self.phase += 1
        self.timer = 0

    def act(self, view: SimView, episode) -> np.ndarray:
        self.timer += 1
        return self._act(view, episode)

    def _act(self, view: SimView, episode) -> np.ndarray:
        raise NotImplementedError


class PickPlaceExpert(Expert):
    """Grasp the target, then (subclasses) carry it to `place_point` and release it; Lift only holds it up."""

    place = True

    def grasp_height(self, view: SimView) -> float:
        bottom, top = view.bottom(TARGET), view.top(TARGET)
        return max(bottom + FINGER_CLEARANCE, 0.5 * (bottom + top), top - PALM_CLEARANCE)

    def place_point(self, view: SimView, episode) -> tuple[np.ndarray, float]:
        """(x, y) to put the target down at and the height of the support surface there."""
        raise NotImplementedError

    def choose_yaw(self, view: SimView, episode) -> float:
        """Gripper yaw for the grasp (kept while carrying and placing)."""
        return grasp_yaw(view, TARGET)

    def _act(self, view: SimView, episode) -> np.ndarray:
        target = view.pos(TARGET)
        if self.phase == 0:  # plan the grasp once
            self.yaw = self.choose_yaw(view, episode)
            self.offset_z = view.pos(TARGET)[2] - self.grasp_height(view)
            tops = [view.top(i) for i in range(len(episode.objects)) if i != TARGET]
            self.clear_z = max(tops, default=0.0) + FINGER_CLEARANCE + 0.02  # fly over the others (a receptacle)
            self.next_phase()
        if self.phase == 1:  # above the target, open
            goal = target + self.jitter * [1, 1, 0] + [0, 0, view.half_height[TARGET] + 0.06]
            if np.hypot(*(view.ee_pos()[:2] - target[:2])) > 0.04:
                goal[2] = max(goal[2], self.clear_z)
            action, err = servo(view, goal, self.yaw, OPEN, self.speed)
            if err < 0.012 or self.timer > 40:
                self.next_phase()
            return action
        if self.phase == 2:  # descend to the grasp height
            goal = np.array([target[0], target[1], target[2] - self.offset_z])
            action, err = servo(view, goal, self.yaw, OPEN, 0.6 * self.speed)
            if err < 0.006 or self.timer > 30:
                self.next_phase()
            return action
        if self.phase == 3:  # close
            goal = np.array([target[0], target[1], target[2] - self.offset_z])
            action, _ = servo(view, goal, self.yaw, CLOSED, 0.3)
            if self.timer > 6:
                self.next_phase()
            return action
        if self.phase == 4:  # lift clear of everything
            if self.timer == 1:
                self.carry_z = self.carry_height(view, episode) + self.lift_extra
            goal = view.ee_pos().copy()
            goal[2] = self.carry_z
            action, err = servo(view, goal, self.yaw, CLOSED, self.speed)
            if err < 0.015 or self.timer > 30:
                self.next_phase()
            return action
        if not self.place:
            action, _ = servo(view, view.ee_pos() * [1, 1, 0] + [0, 0, self.carry_z], self.yaw, CLOSED, 0.3)
            return action
        if self.phase == 5:  # carry above the place point
            xy, support = self.place_point(view, episode)
            hand_offset = view.ee_pos()[:2] - target[:2]  # keep the grasp offset so the object lands on the point
            goal = np.array([*(xy + hand_offset), self.carry_z])
            action, err = servo(view, goal, self.yaw, CLOSED, self.speed)
            if err < 0.01 or self.timer > 60:
                self.release_z = support + (target[2] - view.bottom(TARGET)) + (view.ee_pos()[2] - target[2]) + 0.012
                self.next_phase()
            return action
        if self.phase == 6:  # lower onto the support
            xy, _ = self.place_point(view, episode)
            hand_offset = view.ee_pos()[:2] - target[:2]
            goal = np.array([*(xy + hand_offset), self.release_z])
            action, err = servo(view, goal, self.yaw, CLOSED, 0.5 * self.speed)
            if err < 0.006 or self.timer > 40:
                self.next_phase()
            return action
        if self.phase == 7:  # open
            action, _ = servo(view, view.ee_pos(), self.yaw, OPEN, 0.2)
            if self.timer > 6:
                self.next_phase()
            return action
        if self.timer == 1:  # retreat straight up
            self.retreat = np.array([*view.ee_pos()[:2], max(self.carry_z, view.ee_pos()[2] + 0.06)])
        action, _ = servo(view, self.retreat, self.yaw, OPEN, 0.6)
        return action

    def carry_height(self, view: SimView, episode) -> float:
        """Grip-site height that carries the target clear of every object on the table."""
        tops = [view.top(i) for i in range(len(episode.objects)) if i != TARGET]
        obstacle = max(tops, default=0.0)
        below_site = view.ee_pos()[2] - view.bottom(TARGET)
        return max(0.12, obstacle + below_site + 0.03)


class LiftExpert(PickPlaceExpert):
    place = False

    def carry_height(self, view: SimView, episode) -> float:
        return view.ee_pos()[2] + 0.13


class PlaceOnExpert(PickPlaceExpert):
    def place_point(self, view: SimView, episode):
        return view.pos(REFERENCE)[:2].copy(), view.top(REFERENCE)


class PlaceInExpert(PickPlaceExpert):
    def place_point(self, view: SimView, episode):
        floor = view.pos(REFERENCE)[2] + 0.008  # the bin's and basket's floors are 8 mm thick
        return view.pos(REFERENCE)[:2].copy(), floor


class StackExpert(PickPlaceExpert):
    def place_point(self, view: SimView, episode):
        return view.pos(REFERENCE)[:2].copy(), view.top(REFERENCE)


class PlaceBesideExpert(PickPlaceExpert):
    def place_point(self, view: SimView, episode):
        if not hasattr(self, "_goal"):
            gap = float(self.rng.uniform(0.02, 0.04))
            self._goal = relation_goal(view, episode.relation, gap=gap, episode=episode)
        return self._goal, 0.0

    def choose_yaw(self, view: SimView, episode) -> float:
        """The grasp yaw, or another (15-degree steps) across which the target is as narrow (round or square
        targets, prisms), whichever keeps the fingers and the hand (wide along the fingers' closing axis) farther
        from the other objects: the open fingers around the target at the grasp, the hand beside the reference at
        the goal."""
        yaw = grasp_yaw(view, TARGET)
        width = grasp_width(view, TARGET, yaw)
        turns = (yaw + k * np.pi / 12 for k in range(12))
        candidates = [yaw, *(c for c in turns if grasp_width(view, TARGET, c) < width + 0.002)]
        goal, _ = self.place_point(view, episode)
        others = [i for i in range(len(episode.objects)) if i != TARGET]

        def clearance(c: float) -> float:
            axis = np.array([np.cos(c), np.sin(c)])
            points = [view.pos(TARGET)[:2] + k * 0.055 * axis for k in (-1, 1)]  # the open fingers
            grasp = min(
                (smallmath.norm(p - view.pos(i)[:2]) - view.footprint[i] for p in points for i in others), default=1.0
            )
            hand = [goal + k * HAND_HALF_WIDTH * axis for k in (-1, 1)]
            place = min(smallmath.norm(p - view.pos(REFERENCE)[:2]) - view.footprint[REFERENCE] for p in hand)
            return min(grasp, place)

        return max(candidates, key=clearance)


class ReachExpert(Expert):
    """Descend with closed fingers onto the middle of the target's top and hold still."""

    def _act(self, view: SimView, episode) -> np.ndarray:
        target = view.pos(TARGET)
        top = view.top(TARGET)
        yaw = getattr(self, "yaw", None)
        if yaw is None:
            self.yaw = yaw = grasp_yaw(view, TARGET)
        if self.phase == 0:
            action, err = servo(view, [target[0], target[1], top + 0.06], yaw, CLOSED, self.speed)
            if err < 0.01 or self.timer > 40:
                self.next_phase()
            return action
        if view.touching_gripper(TARGET):
            action, _ = servo(view, view.ee_pos(), yaw, CLOSED, 0.1)
            return action
        action, _ = servo(view, [target[0], target[1], top + 0.004], yaw, CLOSED, 0.35)
        return action


class PushExpert(Expert):
    """Line up behind the target on the far side from the reference, lower the closed fingers and push the target
    back toward its goal beside the reference, re-aiming every step; stop once the relation holds with margin.

    The fingers close across the push line, so the palm's flat side pushes.
    """

    def _act(self, view: SimView, episode) -> np.ndarray:
        if not hasattr(self, "goal"):
            gap = float(self.rng.uniform(0.025, 0.035))
            self.goal = relation_goal(view, episode.relation, gap=gap, episode=episode)
            self.push_z = FINGER_CLEARANCE + 0.004
            self.line = self.goal - view.pos(TARGET)[:2]
            self.line /= max(smallmath.norm(self.line), 1e-6)
            self.replans = 0
        obj = view.pos(TARGET)[:2]
        to_goal = self.goal - obj
        direction = to_goal / max(smallmath.norm(to_goal), 1e-6)
        yaw = float(np.arctan2(self.line[1], self.line[0])) + np.pi / 2
        yaw = min((yaw, yaw + np.pi), key=lambda c: abs(wrap(c - ee_yaw(view))))  # the hand is symmetric
        behind = obj - self.line * (half_extent_along(view, TARGET, -self.line) + 0.05)
        if self.phase == 0:  # above the start point
            action, err = servo(view, [*behind, 0.1], yaw, CLOSED, self.speed)
            if err < 0.012 or self.timer > 50:
                self.next_phase()
            return action
        if self.phase == 1:  # lower behind the object
            action, err = servo(view, [*behind, self.push_z], yaw, CLOSED, 0.6)
            if err < 0.008 or self.timer > 30:
                self.next_phase()
            return action
        if self.phase == 2:  # push along the line, aiming through the object's centre at the goal
            remaining = smallmath.dot(to_goal, self.line)
            lateral = abs(smallmath.dot(to_goal, [-self.line[1], self.line[0]]))
            if remaining < 0.004 or self.timer > 100:
                self.next_phase()
            elif lateral > 0.02 and remaining > 0.02 and self.replans < 2:  # drifted off the line: line up again
                self.replans += 1
                self.line = direction
                self.phase, self.timer = 0, 0
            contact = obj - direction * (half_extent_along(view, TARGET, -direction) - 0.01)
            action, _ = servo(view, [*contact, self.push_z], yaw, CLOSED, 0.3)
            return action
        if self.timer == 1:  # back off and rise
            self.retreat = np.array([*(view.ee_pos()[:2] - self.line * 0.03), 0.1])
        action, _ = servo(view, self.retreat, yaw, CLOSED, 0.5)
        return action


EXPERTS: dict[str, type[Expert]] = {
    "reach": ReachExpert,
    "lift": LiftExpert,
    "place-on": PlaceOnExpert,
    "place-in": PlaceInExpert,
    "place-beside": PlaceBesideExpert,
    "push": PushExpert,
    "stack": StackExpert,
}
"""Task name -> expert class."""
