"""End-effector delta control: a 7-D action in [-1, 1] becomes joint-servo targets through damped least squares.

Each control step (20 Hz) moves a persistent end-effector goal by the action's delta (at most POS_STEP metres and
ROT_STEP radians, world frame), solves one damped-least-squares step of differential IK towards the goal with a
null-space pull to the home posture, and hands the result to the joints' position servos for the physics
substeps. The goal is kept within GOAL_LEASH of the measured pose, so contact cannot wind it up.
"""

from __future__ import annotations

import mujoco
import numpy as np

from csot_bench.sim import geometry, robot

POS_STEP = 0.03
"""Metres of end-effector translation per unit action per control step."""
ROT_STEP = 0.25
"""Radians of end-effector rotation per unit action per control step."""
GOAL_LEASH = 0.05
"""Largest distance (m) the position goal may lead the measured end effector."""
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
        self.goal_pos = np.zeros(3)
        self.goal_quat = np.array([1.0, 0, 0, 0])

    def reset(self, data: mujoco.MjData) -> None:
        """Set the goal to the current end-effector pose."""
        self.goal_pos = data.site_xpos[self.site].copy()
        self.goal_quat = geometry.quat_from_mat(data.site_xmat[self.site].reshape(3, 3))

    def ee_quat(self, data: mujoco.MjData) -> np.ndarray:
        return geometry.quat_from_mat(data.site_xmat[self.site].reshape(3, 3))

    def apply(self, data: mujoco.MjData, action: np.ndarray) -> None:
        """Write servo targets for `action` (7,) already clipped to [-1, 1] into `data.ctrl`."""
        pos = data.site_xpos[self.site]
        quat = self.ee_quat(data)
        goal = self.goal_pos + POS_STEP * action[:3]
        lead = goal - pos
        dist = np.linalg.norm(lead)
        if dist > GOAL_LEASH:
            goal = pos + lead * (GOAL_LEASH / dist)
        self.goal_pos = goal
        self.goal_quat = geometry.quat_mul(geometry.quat_from_rotvec(ROT_STEP * action[3:6]), self.goal_quat)
        rot_err = geometry.rotvec_from_quat(geometry.quat_mul(self.goal_quat, geometry.quat_conj(quat)))
        angle = np.linalg.norm(rot_err)
        if angle > 2 * ROT_STEP:  # re-anchor an orientation goal the arm could not follow
            self.goal_quat = geometry.quat_mul(geometry.quat_from_rotvec(rot_err * (2 * ROT_STEP / angle)), quat)
            rot_err = rot_err * (2 * ROT_STEP / angle)
        err = np.concatenate([goal - pos, rot_err])

        mujoco.mj_jacSite(self.model, data, self._jacp, self._jacr, self.site)
        jac = np.concatenate([self._jacp[:, self.arm_dof], self._jacr[:, self.arm_dof]])  # (6, 7)
        pinv = jac.T @ np.linalg.inv(jac @ jac.T + (DAMPING**2) * _EYE6)  # damped pseudo-inverse (7, 6)
        q = data.qpos[self.arm_qpos]
        dq = pinv @ err + (_EYE7 - pinv @ jac) @ (NULLSPACE_GAIN * (self.home_qpos - q))
        lo, hi = self.model.actuator_ctrlrange[self.arm_act].T
        data.ctrl[self.arm_act] = np.clip(q + dq, lo, hi)
        half_width = robot.FINGER_OPEN * (1.0 - action[6]) / 2.0
        data.ctrl[self.finger_act] = [half_width, -half_width]
