"""The push route planner (`push_routes`): around the reference, within reach, ending on the relation's axis."""

import math

import pytest

from csot_bench.experts.push_routes import REACH, ROUTE_CLEARANCE, push_goal, push_routes, route_clear
from csot_bench.tasks.base import RELATION_DIRECTIONS

REFERENCE, RT, RR = (0.0, 0.0), 0.03, 0.035
START_DISTANCE = RT + RR + 0.1
BEARINGS = [math.radians(a) for a in range(-180, 180, 30)]


def _start(bearing: float) -> tuple[float, float]:
    return REFERENCE[0] + START_DISTANCE * math.cos(bearing), REFERENCE[1] + START_DISTANCE * math.sin(bearing)


def _segment_distance(point, p, q) -> float:
    dx, dy = q[0] - p[0], q[1] - p[1]
    t = min(max(((point[0] - p[0]) * dx + (point[1] - p[1]) * dy) / (dx * dx + dy * dy), 0.0), 1.0)
    return math.hypot(point[0] - p[0] - t * dx, point[1] - p[1] - t * dy)


@pytest.mark.parametrize("tall", [False, True])
@pytest.mark.parametrize("relation", list(RELATION_DIRECTIONS))
@pytest.mark.parametrize("bearing", BEARINGS)
def test_routes_go_around_the_reference_within_reach(relation, bearing, tall):
    routes = push_routes(_start(bearing), REFERENCE, RT, RR, relation, REACH, tall)
    assert routes or tall, "past a low reference every start bearing should have a route"
    assert push_routes(_start(bearing), REFERENCE, RT, RR, relation, None, tall), "without a reach limit, always"
    goal = push_goal(REFERENCE, RT, RR, relation)
    for points in routes:
        assert points[0] == _start(bearing) and points[-1] == goal
        assert all(REACH[0][0] <= x <= REACH[0][1] and REACH[1][0] <= y <= REACH[1][1] for x, y in points)
        for p, q in zip(points, points[1:]):
            assert _segment_distance(REFERENCE, p, q) >= RT + RR + ROUTE_CLEARANCE - 1e-9


def test_goal_is_on_the_relation_axis():
    for relation, (dx, dy) in RELATION_DIRECTIONS.items():
        gx, gy = push_goal(REFERENCE, RT, RR, relation)
        ox, oy = gx - REFERENCE[0], gy - REFERENCE[1]
        assert abs(ox * dy - oy * dx) < 1e-12 and ox * dx + oy * dy > RT + RR


def test_a_blocked_way_round_leaves_the_other():
    start = _start(math.radians(-90.0))  # right of the reference, to be pushed left of it: both ways are half turns
    routes = push_routes(start, REFERENCE, RT, RR, "left of", REACH, False)
    behind = [p for p in routes if min(x for x, _ in p) < REFERENCE[0] - RR]
    front = [p for p in routes if max(x for x, _ in p) > REFERENCE[0] + RR]
    assert behind and front
    obstacle = [(max(x for x, _ in front[0]), REFERENCE[1], 0.02, True)]  # on the arc in front of the reference
    assert not any(route_clear(p, RT, obstacle) for p in front if p in front[:1])
    assert any(route_clear(p, RT, obstacle) for p in behind)
