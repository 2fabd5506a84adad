"""Motion primitives of the scripted experts: servo the end effector to a pose with the 7-D delta action.

Experts act on privileged simulator state (`SimView`) and the episode spec; they emit the same actions a policy
would, through the same controller.
"""

from __future__ import annotations

import numpy as np

from csot_bench.sim import geometry, smallmath
from csot_bench.sim.controller import POS_STEP, ROT_STEP
from csot_bench.sim.state import SimView

OPEN, CLOSED = -1.0, 1.0
DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
"""Gripper orientation pointing down at yaw 0. The fingers close along the end-effector x axis, so `yaw` below is
the direction of the closing axis in the table plane."""


def down_quat(yaw: float) -> np.ndarray:
    """End-effector orientation pointing straight down, rotated by `yaw` about the vertical."""
    return geometry.quat_mul(geometry.yaw_quat(yaw), geometry.quat_from_mat(DOWN))


def ee_yaw(view: SimView) -> float:
    x_axis = view.data.site_xmat[view.scene.grip_site].reshape(3, 3)[:, 0]
    return float(np.arctan2(x_axis[1], x_axis[0]))


def wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def servo(view: SimView, pos: np.ndarray, yaw: float, gripper: float, speed: float = 1.0) -> tuple[np.ndarray, float]:
    """Action moving the end effector toward (`pos`, pointing down at `yaw`); returns (action, position error)."""
    err = np.asarray(pos) - view.ee_pos()
    action = np.zeros(7)
    action[:3] = np.clip(err / POS_STEP * 1.2, -speed, speed)
    rot = geometry.rotvec_from_quat(geometry.quat_mul(down_quat(yaw), geometry.quat_conj(view.ee_quat())))
    action[3:6] = np.clip(rot / ROT_STEP, -1.0, 1.0)
    action[6] = gripper
    return action, smallmath.norm(err)


def grasp_yaw(view: SimView, i: int) -> float:
    """Gripper yaw that closes the fingers across object `i`'s narrower horizontal side, nearest the current yaw."""
    points = np.concatenate([view.scene._geom_points(g) for g in view.scene.obj_geoms[i]])
    extent = points[:, :2].max(0) - points[:, :2].min(0)
    mat = view.data.xmat[view.scene.obj_bodies[i]].reshape(3, 3)
    body_yaw = float(np.arctan2(mat[1, 0], mat[0, 0]))
    base = body_yaw + (0.0 if extent[0] < extent[1] else np.pi / 2)  # the narrow axis: close the fingers along it
    square = abs(extent[0] - extent[1]) < 0.004
    candidates = [base + k * (np.pi / 2 if square else np.pi) for k in range(4 if square else 2)]
    current = ee_yaw(view)
    return min(candidates, key=lambda c: abs(wrap(c - current)))


def grasp_width(view: SimView, i: int, yaw: float) -> float:
    """Object width between the fingers when grasped at `yaw`."""
    points = np.concatenate([view.scene._geom_points(g) for g in view.scene.obj_geoms[i]])
    mat = view.data.xmat[view.scene.obj_bodies[i]].reshape(3, 3)
    world = smallmath.rotate_rows(points, mat)
    axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    proj = smallmath.rows_dot(world, axis)
    return float(proj.max() - proj.min())


def half_extent_along(view: SimView, i: int, direction: np.ndarray) -> float:
    """How far object `i` reaches from its centre along the horizontal unit vector `direction` (m)."""
    points = np.concatenate([view.scene._geom_points(g) for g in view.scene.obj_geoms[i]])
    mat = view.data.xmat[view.scene.obj_bodies[i]].reshape(3, 3)
    world = smallmath.rotate_rows(points, mat)
    return float(np.max(smallmath.rows_dot(world[:, :2], direction)))
