"""Small rotation and camera helpers (pure numpy), shared by the scene, controller and tasks."""

from __future__ import annotations

import numpy as np

from csot_bench.sim import smallmath


def quat_from_mat(mat: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a 3x3 rotation matrix."""
    import mujoco

    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(mat, dtype=np.float64).ravel())
    return quat


def mat_from_quat(quat: np.ndarray) -> np.ndarray:
    import mujoco

    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=np.float64))
    return mat.reshape(3, 3)


def quat_from_rotvec(rotvec: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of an axis-angle vector (rad)."""
    angle = smallmath.norm(rotvec)
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    axis = np.asarray(rotvec) / angle
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def rotvec_from_quat(quat: np.ndarray) -> np.ndarray:
    """Axis-angle vector (rad) of a quaternion, angle in [0, pi]."""
    q = np.asarray(quat, dtype=np.float64)
    if q[0] < 0:
        q = -q
    sin_half = smallmath.norm(q[1:])
    if sin_half < 1e-12:
        return np.zeros(3)
    angle = 2.0 * np.arctan2(sin_half, q[0])
    return q[1:] / sin_half * angle


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def quat_conj(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def spherical_offset(azimuth_deg: float, elevation_deg: float, distance: float) -> np.ndarray:
    """Offset from a look-at point to a viewer at (azimuth from +x, elevation above the table, distance)."""
    az, el = np.deg2rad(azimuth_deg), np.deg2rad(elevation_deg)
    return distance * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def look_at_quat(eye: np.ndarray, target: np.ndarray, up: np.ndarray = (0.0, 0.0, 1.0)) -> np.ndarray:
    """MuJoCo camera quaternion at `eye` looking at `target` (MuJoCo cameras look along their -z, y up)."""
    forward = np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    forward /= smallmath.norm(forward)
    right = np.cross(forward, up)
    right /= smallmath.norm(right)
    cam_up = np.cross(right, forward)
    return quat_from_mat(np.stack([right, cam_up, -forward], axis=1))


def tilt_angle(quat: np.ndarray) -> float:
    """Angle (rad) between a body's z axis and the world's z axis."""
    return float(np.arccos(np.clip(mat_from_quat(quat)[2, 2], -1.0, 1.0)))
