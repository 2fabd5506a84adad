"""Push route geometry shared by the episode sampler and the push expert: pure plane geometry, no simulator.

A push route is a list of target waypoints from its start to a relation's goal beside the reference: straight legs
(out to an arc, along its chords around the reference, in to the goal), each pushed by the closed fingers lined up
behind the target. The sampler keeps a push layout only if every relation has a route (`push_routes`); the expert
takes one of them clear of the distractors.
"""

from __future__ import annotations

import math

from csot_bench.tasks.base import RELATION_DIRECTIONS

FINGER_CLEARANCE = 0.013
"""Height (m) of the grip site above a support that keeps the fingertips (0.9 cm below the site) off it."""
REACH = ((-0.25, 0.23), (-0.33, 0.33))
"""Table region the gripper can reach pointing down (where the hand pushes)."""
GOAL_GAP = 0.03
"""Free gap (m) between target and reference at a relation's goal point (the one the experts aim at)."""

PUSH_Z = FINGER_CLEARANCE + 0.004
"""Grip-site height (m) of a push: the fingertips 8 mm above the table, the hand's body PALM_LIFT higher."""
PALM_LIFT = 0.031
"""Height (m) of the underside of the hand's body above the grip site; below it are only the fingers."""
PALM_HALF = (0.032, 0.106)
"""Half extents (m) of the hand's body on the table plane during a push: along the push line, and across it (the
fingers' closing axis; its mesh's bounding box, a little wider than HAND_HALF_WIDTH)."""
FINGERS_HALF = (0.011, 0.026)
"""Half extents (m) of the closed fingers on the table plane during a push: along the push line, and across it."""
PASS_UNDER = PUSH_Z + PALM_LIFT - 0.006
"""Tallest object (m) the hand's body passes over during a push; taller ones must stay clear of all of it."""
LINEUP = 0.03
"""Gap (m) from the target's footprint to the hand's centre where the hand lowers behind the target for a leg."""
ARC_STEP = math.radians(90.0)
"""Largest turn (rad) around the reference of one leg of a push route."""
ARC_WIDER = 0.04
"""Extra radius (m) of the wider arc a route may take around the reference (room past distractors on the least)."""
ROUTE_CLEARANCE = 0.015
"""Least gap (m) a push route keeps between the hand or the target and the other objects."""
LEG_STEPS, PUSH_STEP = 40, 0.011
"""Estimate of a push leg's control steps: LEG_STEPS to line up behind the target, then one per PUSH_STEP (m)."""
ROUTE_STEPS = 300
"""Most control steps a push route may take by that estimate (the task allows 400)."""


def rest_top(obj) -> float:
    """Height (m) of the top of the object of spec `obj` resting on the table (meshes count as infinitely tall)."""
    s = [float(v) * obj.scale for v in obj.size]
    if obj.shape.startswith("mesh:"):
        return math.inf
    if obj.shape in ("sphere", "capsule"):  # a capsule lies on its side
        return 2.0 * s[0]
    if obj.shape == "bar3":  # an equilateral triangle on a side: 1.5 circumradii high
        return 1.5 * s[0]
    if obj.shape in ("box", "ellipsoid"):
        return 2.0 * s[2]
    return 2.0 * s[1]  # cylinder, prisms, pyramids: (radius, half-height)


def _box_gap(along: float, across: float, lo: float, hi: float, half: tuple[float, float]) -> float:
    """Distance from a point (`along`, `across` of a leg's line) to the area the hand's part of half extents
    `half` sweeps while its centre moves from `lo` to `hi` along the line."""
    da = max(lo - half[0] - along, along - hi - half[0], 0.0)
    return math.hypot(da, max(abs(across) - half[1], 0.0))


def _in_reach(x: float, y: float, reach) -> bool:
    return reach is None or (reach[0][0] <= x <= reach[0][1] and reach[1][0] <= y <= reach[1][1])


def _leg_clear(p, q, rt: float, obstacles, reach, clearance: float = ROUTE_CLEARANCE) -> bool:
    """Whether pushing a target of footprint radius `rt` from `p` to `q` keeps it, the fingers and (past objects
    taller than PASS_UNDER) the hand's body `clearance` from every obstacle (x, y, radius, tall), with the hand's
    centre and the target in the `reach` box (None: anywhere)."""
    length = math.hypot(q[0] - p[0], q[1] - p[1])
    ux, uy = (q[0] - p[0]) / length, (q[1] - p[1]) / length
    lo, hi = -(rt + LINEUP), length - 0.5 * rt  # the hand's centre along the line: lowered, at the end
    ends = ((p[0] + lo * ux, p[1] + lo * uy), (p[0] + hi * ux, p[1] + hi * uy), q)
    if not all(_in_reach(x, y, reach) for x, y in ends):
        return False
    for ox, oy, radius, tall in obstacles:
        along = (ox - p[0]) * ux + (oy - p[1]) * uy
        across = (oy - p[1]) * ux - (ox - p[0]) * uy
        free = radius + clearance
        if math.hypot(along - min(max(along, 0.0), length), across) < rt + free:
            return False
        if _box_gap(along, across, lo, hi, FINGERS_HALF) < free or (
            tall and _box_gap(along, across, lo, hi, PALM_HALF) < free
        ):
            return False
    return True


def route_steps(points) -> float:
    """Estimate of the control steps a push route takes (LEG_STEPS, PUSH_STEP)."""
    legs = zip(points, points[1:])
    return sum(LEG_STEPS + math.hypot(q[0] - p[0], q[1] - p[1]) / PUSH_STEP for p, q in legs)


def push_goal(reference, rt: float, rr: float, relation: str) -> tuple[float, float]:
    """Where a push route ends: on the relation's axis from `reference`, GOAL_GAP beyond the footprints."""
    dx, dy = RELATION_DIRECTIONS[relation]
    d = rt + rr + GOAL_GAP
    return reference[0] + d * dx, reference[1] + d * dy


def _arc_routes(start, reference, rt: float, rr: float, relation: str, tall: bool, clearance: float = ROUTE_CLEARANCE):
    """Candidate routes from `start` around `reference` to the relation's goal, both ways round: (out or in to the
    arc's radius,) along chords of an arc at that radius, the last ending on the relation's axis, then in to the
    goal. The arc's radius is the least that keeps the target, the fingers and (past a reference taller than
    PASS_UNDER) the hand's body `clearance` off the reference on every chord, or ARC_WIDER more."""
    goal = push_goal(reference, rt, rr, relation)
    yield [start, goal]
    ox, oy = start[0] - reference[0], start[1] - reference[1]
    d0, a0 = math.hypot(ox, oy), math.atan2(oy, ox)
    ag = math.atan2(goal[1] - reference[1], goal[0] - reference[0])
    side = rr + (PALM_HALF[1] if tall else max(rt, FINGERS_HALF[1])) + clearance + 0.002  # chords: 2 mm spare
    for sense in (1.0, -1.0):
        turn = (sense * (ag - a0)) % (2 * math.pi)
        if turn < 1e-6:  # on the relation's axis already: the direct route
            continue
        fewest = max(1, math.ceil(turn / ARC_STEP - 1e-9))
        for n, wider in ((fewest, 0.0), (fewest + 1, 0.0), (fewest, ARC_WIDER)):
            step = sense * turn / n
            radius = side / math.cos(0.5 * step) + wider
            points = [start]
            if abs(radius - d0) > 0.005:  # out (or in) to the arc first
                points.append((reference[0] + radius * math.cos(a0), reference[1] + radius * math.sin(a0)))
            points += [
                (reference[0] + radius * math.cos(a0 + k * step), reference[1] + radius * math.sin(a0 + k * step))
                for k in range(1, n + 1)
            ]
            yield points + [goal]


def route_clear(points, rt: float, obstacles, reach=None, clearance: float = ROUTE_CLEARANCE) -> bool:
    """Whether every leg of the push route `points` is `clearance` clear (`_leg_clear`) of the `obstacles` within
    `reach`."""
    return all(_leg_clear(p, q, rt, obstacles, reach, clearance) for p, q in zip(points, points[1:]))


def push_routes(
    start,
    reference,
    rt: float,
    rr: float,
    relation: str,
    reach,
    tall_reference: bool,
    clearance: float = ROUTE_CLEARANCE,
):
    """The candidate push routes (target waypoints, the last the goal; `_arc_routes`) `clearance` clear of the
    reference within `reach` (None: anywhere) that take at most ROUTE_STEPS by `route_steps`, quickest first.
    `tall_reference`: whether the reference is taller than PASS_UNDER (the hand's body must then pass beside it)."""
    others = [(reference[0], reference[1], rr, tall_reference)]
    routes = [
        points
        for points in _arc_routes(start, reference, rt, rr, relation, tall_reference, clearance)
        if route_steps(points) <= ROUTE_STEPS and route_clear(points, rt, others, reach, clearance)
    ]
    return sorted(routes, key=route_steps)
