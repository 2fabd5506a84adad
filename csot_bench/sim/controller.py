"""End-effector delta control: a 7-D action in [-1, 1] becomes joint-servo targets through damped least squares.

Each control step (20 Hz) asks for an end-effector displacement from the measured pose (at most POS_STEP metres
and ROT_STEP radians, world frame), as robosuite's OSC_POSE delta mode does. One damped-least-squares step of
differential IK, with a null-space pull to the home posture, turns it into joint targets for the position servos,
which track them during the physics substeps. A zero action holds the current pose.
"""

from __future__ import annotations

import mujoco
import numpy as np

from csot_bench.sim import geometry, robot

POS_STEP = 0.03
"""Metres of end-effector translation per unit action per control step."""
ROT_STEP = 0.25
"""Radians of end-effector rotation per unit action per control step."""
DAMPING = 0.05
NULLSPACE_GAIN = 0.1
_EYE6, _EYE7 = np.eye(6), np.eye(7)


class EEDeltaController:
    """Tracks end-effector delta actions on one SceneModel's arm."""

    def __init__(self, model: mujoco.MjModel, arm_qpos: np.ndarray, arm_dof: np.ndarray, site: int,
                 arm_act: np.ndarray, finger_act: np.ndarray, home_qpos: np.ndarray):
        self.model, self.site = model, site
        self.arm_qpos, self.arm_dof, self.arm_act, self.finger_act = arm_qpos, arm_dof, arm_act, finger_act
        self.home_qpos = home_qpos
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        lo, hi = model.actuator_ctrlrange[arm_act].T
        self._lo, self._hi = lo.copy(), hi.copy()

    def apply(self, data: mujoco.MjData, action: np.ndarray) -> None:
        """Write servo targets for `action` (7,), already clipped to [-1, 1], into `data.ctrl`."""
        err = np.concatenate([POS_STEP * action[:3], ROT_STEP * action[3:6]])  # (6,) twist to the goal
        mujoco.mj_jacSite(self.model, data, self._jacp, self._jacr, self.site)
        jac = np.concatenate([self._jacp[:, self.arm_dof], self._jacr[:, self.arm_dof]])  # (6, 7)
        pinv = jac.T @ np.linalg.inv(jac @ jac.T + (DAMPING**2) * _EYE6)  # damped pseudo-inverse (7, 6)
        q = data.qpos[self.arm_qpos]
        dq = pinv @ err + (_EYE7 - pinv @ jac) @ (NULLSPACE_GAIN * (self.home_qpos - q))
        data.ctrl[self.arm_act] = np.clip(q + dq, self._lo, self._hi)
        half_width = robot.FINGER_OPEN * (1.0 - action[6]) / 2.0
        data.ctrl[self.finger_act] = [half_width, -half_width]


def ee_quat(data: mujoco.MjData, site: int) -> np.ndarray:
    return geometry.quat_from_mat(data.site_xmat[site].reshape(3, 3))
