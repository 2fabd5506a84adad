"""Scripted experts, one per task, kept in a table keyed by task name (`EXPERTS`, like Meta-World's policy map).

Each expert is a small phase machine over privileged state: approach above the target, descend, close, lift,
carry, lower, release, retreat (pick-and-place family), or push the target along a route of straight legs around the
reference to its goal, lining up behind it for each leg and re-aiming every step (push), or descend onto the target's
top (reach). A per-episode `rng` perturbs heights, offsets and speed a little so demonstrations are diverse.
"""

from __future__ import annotations

import math
from dataclasses import replace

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
from csot_bench.experts.push_routes import (
    FINGER_CLEARANCE,
    LINEUP,
    PASS_UNDER,
    PUSH_Z,
    REACH,
    ROUTE_CLEARANCE,
    push_goal,
    push_routes,
    rest_top,
    route_clear,
    route_steps,
)
from csot_bench.factors.pools import OBJECT_CATEGORIES
from csot_bench.sim import smallmath
from csot_bench.sim.state import SimView
from csot_bench.tasks.base import (
    REFERENCE,
    RELATION_DIRECTIONS,
    RELATION_GAP,
    RELATION_SECTOR,
    TARGET,
    relation_goal,
    relation_holds_xy,
    table_radii,
)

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


EXPERT_CLEARANCES = (0.022, ROUTE_CLEARANCE)
"""Gaps (m) `expert_route` tries to keep from the other objects, widest first (the sampler plans with the least)."""
TRANSIT_MARGIN = 0.08
"""Distance (m) from the hand's move between legs within which an object's top sets how high the hand goes."""
TALL_RATIO = 1.3
"""An upright target whose half height exceeds this many times its radius (a can) is pushed as tall."""
TALL_DEPTH, TALL_RAMP, TALL_WAIT = 0.012, (0.1, 0.04), 25
"""Pushing a tall target: how far into it the hand aims (m), the speed limit's start and gain per step of a leg,
and the most steps the hand waits above the next leg's start for the target to stop rocking."""
CAPSULE_SPEED = 0.4
"""Factor on the push speed for a capsule, which rolls only across its axis and, pushed at the full speed, rolls off
the leg's line into the reference (object test L3: 77.5% of 40 seeds at the full speed, 87.5% at this factor)."""
THIN_TOP, THIN_PUSH_Z = 0.025, 0.013
"""A target whose top is below THIN_TOP (m; a disc) is pushed with the grip site at THIN_PUSH_Z instead of PUSH_Z
(fingertips 4 mm above the table): at PUSH_Z the fingers ride up onto it and stall (object test L3 with both
changes: 97.5%)."""


def _rests_elsewhere(points, reference, rt: float, rr: float, relation: str) -> bool:
    """Whether the target rests between legs of the route `points` inside another relation's success region."""
    others = [r for r in RELATION_DIRECTIONS if r != relation]
    return any(relation_holds_xy(r, p, reference, rt, rr) for p in points[1:-1] for r in others)


def _rest_outside(points, reference, rt: float, rr: float, relation: str) -> list:
    """`points` with each rest between legs inside another relation's success region moved out along its bearing
    from the reference to just past the region's reach."""
    out = list(points)
    for k in range(1, len(points) - 1):
        if _rests_elsewhere(points[k - 1 : k + 2], reference, rt, rr, relation):
            ox, oy = points[k][0] - reference[0], points[k][1] - reference[1]
            scale = (rt + rr + RELATION_GAP + 0.01) / math.hypot(ox, oy)
            out[k] = (reference[0] + ox * scale, reference[1] + oy * scale)
    return out


def expert_route(episode) -> list:
    """The push route `PushExpert` takes in `episode`: of `push_routes` within REACH, the quickest that keeps the
    widest of EXPERT_CLEARANCES from the reference and the distractors, the first of them whose rests between legs
    are outside the other relations' success regions as planned or once moved out of them (`_rest_outside`, if still
    clear), else the first; failing all, the sampler's: the quickest (within REACH where there is one) clear of the
    distractors, else clear of them but for the hand's body, else the quickest."""
    objects, radii = episode.objects, table_radii(episode)
    start, reference = objects[TARGET].xy, objects[REFERENCE].xy
    tall = rest_top(objects[REFERENCE]) > PASS_UNDER
    args = (start, reference, radii[TARGET], radii[REFERENCE], episode.relation)
    obstacles = [(*o.xy, radii[i], rest_top(o) > PASS_UNDER) for i, o in enumerate(objects) if i > REFERENCE]
    found = []  # clear of everything by the widest clearance first, then quickest
    for clearance in EXPERT_CLEARANCES:
        routes = push_routes(*args, REACH, tall, clearance)
        found += [p for p in routes if route_clear(p, radii[TARGET], obstacles, clearance=clearance)]
    if found:
        others = [(*reference, radii[REFERENCE], tall), *obstacles]
        for points in found:
            if not _rests_elsewhere(points, reference, *args[2:]):
                return points
            moved = _rest_outside(points, reference, *args[2:])
            if route_clear(moved, radii[TARGET], others, REACH, ROUTE_CLEARANCE):
                return moved
        return found[0]
    routes = push_routes(*args, REACH, tall) or push_routes(*args, None, tall)
    low = [(x, y, r, False) for x, y, r, _ in obstacles]  # as if the hand's body passed over them all
    for others in (obstacles, low):
        for points in routes:
            if route_clear(points, radii[TARGET], others):
                return points
    return routes[0] if routes else [start, push_goal(reference, radii[TARGET], radii[REFERENCE], episode.relation)]


REPLAN_ERROR = 0.04
"""Distance (m) from a leg's end past which `PushExpert` plans the rest of its route again from where the target is
(it also does so where the target comes to rest outside the relation's region after the last leg)."""
MAX_REPLANS = 2
"""Most times `PushExpert` plans its route again in an episode."""


def layout_now(view: SimView, episode):
    """`episode` with every object's table position replaced by where it is now (what a re-plan starts from)."""
    objects = tuple(
        replace(o, xy=(float(view.pos(i)[0]), float(view.pos(i)[1]))) for i, o in enumerate(episode.objects)
    )
    return replace(episode, objects=objects)


def _segment_distance(p, a, b) -> float:
    """Distance from the point `p` to the segment from `a` to `b` (arrays, on the table plane)."""
    ab, ap = b - a, p - a
    t = min(max(smallmath.dot(ap, ab) / max(smallmath.dot(ab, ab), 1e-12), 0.0), 1.0)
    return smallmath.norm(ap - t * ab)


class PushExpert(Expert):
    """Push the target along a route of straight legs planned once from the episode's start layout
    (`expert_route`: the quickest clear of the reference and the distractors by the widest of EXPERT_CLEARANCES,
    either way round the reference, resting outside the other relations' regions where it can). Where the target
    starts on another side of the reference than the instructed one, the route goes out (or in) to an arc and along
    its chords around the reference, then radially in to the goal beside it.
    For each leg the closed fingers line up behind the target (back off, rise above whatever is near, move, lower)
    and push it toward the leg's end, re-aiming every step through its centre; the last leg slows down toward the
    goal and stops there (short of it by what the target would slide or roll).

    The fingers close across the push line, so the palm's flat side pushes. A tall target (a can) leans about 14
    degrees onto its front rim while pushed and rolls off the line or falls if struck or stopped hard: the hand
    speeds up and slows down along each of its legs and waits for it to stop rocking before lowering behind it.
    A target that ends a leg more than REPLAN_ERROR from the leg's end (it rolled or slid off the line), or comes to
    rest after the last leg outside the relation's region, gets a new route from where it is, up to MAX_REPLANS
    times and only while the route's estimate (`route_steps`) fits in the steps left.
    """

    def act(self, view: SimView, episode) -> np.ndarray:
        self.steps = getattr(self, "steps", 0) + 1
        return super().act(view, episode)

    def plan(self, view: SimView, episode) -> None:
        self.route_replans = 0
        self.gap = float(self.rng.uniform(0.025, 0.035))
        self._follow(view, episode, expert_route(episode))

    def replan(self, view: SimView, episode) -> bool:
        """Plan the rest of the way from the current layout; False (nothing changes) if out of re-plans or time."""
        if self.route_replans >= MAX_REPLANS:
            return False
        route = expert_route(layout_now(view, episode))
        if route_steps(route) > episode.max_steps - self.steps:
            return False
        self.route_replans += 1
        self._follow(view, episode, route)
        self.phase, self.timer = 0, 0
        return True

    def _follow(self, view: SimView, episode, route) -> None:
        self.round = not OBJECT_CATEGORIES[episode.objects[TARGET].category].upright
        self.capsule = episode.objects[TARGET].shape == "capsule"
        self.push_z = PUSH_Z if view.top(TARGET) > THIN_TOP else THIN_PUSH_Z
        radius = half_extent_along(view, TARGET, np.array([1.0, 0.0]))
        self.tall = not self.round and view.half_height[TARGET] > TALL_RATIO * radius
        goal = relation_goal(view, episode.relation, gap=self.gap, episode=episode)
        self.waypoints = [np.asarray(p, dtype=np.float64) for p in route[1:-1]] + [goal]
        self.leg, self.replans = 0, 0
        self.start_leg(view)

    def start_leg(self, view: SimView) -> None:
        """Aim the next leg from the target's position at its waypoint."""
        self.backoff = getattr(self, "line", np.zeros(2))
        line = self.waypoints[self.leg] - view.pos(TARGET)[:2]
        self.line = line / max(smallmath.norm(line), 1e-6)

    def _transit_top(self, view: SimView, a, b) -> float:
        """The highest top of the objects within TRANSIT_MARGIN of the hand's move from `a` to `b` on the table."""
        n = len(view.scene.obj_bodies)
        near = [view.top(i) for i in range(n) if _segment_distance(view.pos(i)[:2], a, b) < TRANSIT_MARGIN]
        return max(near, default=0.0)

    def _act(self, view: SimView, episode) -> np.ndarray:
        if not hasattr(self, "waypoints"):
            self.plan(view, episode)
        obj = view.pos(TARGET)[:2]
        last = self.leg == len(self.waypoints) - 1
        to_goal = self.waypoints[self.leg] - obj
        direction = to_goal / max(smallmath.norm(to_goal), 1e-6)
        yaw = float(np.arctan2(self.line[1], self.line[0])) + np.pi / 2
        yaw = min((yaw, yaw + np.pi), key=lambda c: abs(wrap(c - ee_yaw(view))))  # the hand is symmetric
        behind = obj - self.line * (half_extent_along(view, TARGET, -self.line) + LINEUP)
        if self.phase == 0:  # back off the target and rise clear of it and of whatever is near the way
            if self.timer == 1:
                here = view.ee_pos()[:2] - self.backoff * 0.02
                top = max(view.top(TARGET), self._transit_top(view, here, behind))
                self.lift = max(0.1 if self.leg == 0 else 0.0, top + 0.035, PUSH_Z + 0.05)
                self.clear_point = np.array([*here, max(view.ee_pos()[2], self.lift)])
            action, err = servo(view, self.clear_point, yaw, CLOSED, self.speed)
            if err < 0.012 or self.timer > 15:
                self.next_phase()
            return action
        if self.phase == 1:  # above the leg's start
            action, err = servo(view, [*behind, self.lift], yaw, CLOSED, self.speed)
            standing = not self.tall or self.timer > TALL_WAIT or view.settled(TARGET)  # a tall one may still rock
            if (err < 0.012 and standing) or self.timer > 50:
                self.next_phase()
            return action
        if self.phase == 2:  # lower behind the object
            action, err = servo(view, [*behind, self.push_z], yaw, CLOSED, 0.9)
            if err < 0.008 or self.timer > 30:
                self.next_phase()
            return action
        if self.phase == 3:  # push along the leg, aiming through the object's centre at its end
            remaining = smallmath.dot(to_goal, self.line)
            lateral = abs(smallmath.dot(to_goal, [-self.line[1], self.line[0]]))
            slide = 0.004 + (0.15 if self.round else 0.05) * view.speed(TARGET)[0]  # what it slides or rolls on
            if remaining < (slide if last else 0.01) or self.timer > 100:
                if last:
                    self.next_phase()
                elif smallmath.norm(self.waypoints[self.leg] - obj) <= REPLAN_ERROR or not self.replan(view, episode):
                    self.leg += 1
                    self.start_leg(view)
                    self.phase, self.timer = 0, 0
            elif lateral > 0.02 and remaining > 0.02 and self.replans < 2:  # drifted off the line: line up again
                self.replans += 1
                self.backoff, self.line = self.line, direction
                self.phase, self.timer = 0, 0
            depth = 0.01 if last else 0.025  # how far into the object the hand aims: the push speed
            speed = (0.3 if last else 0.45) * (CAPSULE_SPEED if self.capsule else 1.0)
            if self.tall:  # it tips and rolls on its rim when struck or stopped hard: ramp the speed up and down
                depth = min(depth, TALL_DEPTH)
                ramp_down = float(np.clip(remaining / 0.04 * speed, 0.06, speed))
                speed = min(speed, TALL_RAMP[0] + TALL_RAMP[1] * self.timer, ramp_down)
            if last:  # slow down toward the goal
                speed = float(np.clip(remaining / 0.04 * speed, 0.06, speed))
            contact = obj - direction * (half_extent_along(view, TARGET, -direction) - depth)
            action, _ = servo(view, [*contact, self.push_z], yaw, CLOSED, speed)
            return action
        if self.timer == 1:  # back off and rise
            self.retreat = np.array([*(view.ee_pos()[:2] - self.line * 0.03), 0.1])
        if self.timer > 15 and view.settled(TARGET) and not self._holds(view, episode):
            self.replan(view, episode)  # the next step lines up for the new route's first leg
        action, _ = servo(view, self.retreat, yaw, CLOSED, 0.5)
        return action

    def _holds(self, view: SimView, episode) -> bool:
        """Whether the target rests inside the instructed relation's region, 5 mm short of its edges."""
        radii = table_radii(episode)
        target, reference = view.pos(TARGET)[:2], view.pos(REFERENCE)[:2]
        ox, oy = target - reference
        dx, dy = RELATION_DIRECTIONS[episode.relation]
        distance = math.hypot(ox, oy)
        lateral = abs(ox * dy - oy * dx)
        inside = relation_holds_xy(episode.relation, target, reference, radii[TARGET], radii[REFERENCE])
        return (
            inside
            and distance <= radii[TARGET] + radii[REFERENCE] + RELATION_GAP - 0.005
            and (lateral <= distance * math.sin(RELATION_SECTOR) - 0.005)
        )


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
