"""End-effector delta control: a 7-D action in [-1, 1] becomes joint-servo targets through damped least squares.

Each control step (20 Hz) asks for an end-effector displacement from the measured pose (at most POS_STEP metres
and ROT_STEP radians, world frame), as robosuite's OSC_POSE delta mode does. One damped-least-squares step of
differential IK, with a null-space pull to the home posture, turns it into joint targets for the position servos,
which track them during the physics substeps. A zero action holds the current pose.

With J the (6, 7) arm Jacobian of the grip site, e the requested twist, lambda = DAMPING and
n = NULLSPACE_GAIN * (q_home - q) the null-space pull, the joint step is

    dq = n + J^T (J J^T + lambda^2 I)^{-1} (e - J n),

algebraically equal to the damped pseudo-inverse form J+ e + (I - J+ J) n with J+ = J^T (J J^T + lambda^2 I)^{-1}.
It is evaluated with MuJoCo's own fixed-order routines (a Cholesky factorization of the 6x6 SPD matrix and
triangular solves) rather than BLAS / LAPACK, so the targets do not depend on the BLAS thread count or kernel.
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


class EEDeltaController:
    """Tracks end-effector delta actions on one SceneModel's arm."""

    def __init__(
        self,
        model: mujoco.MjModel,
        arm_qpos: np.ndarray,
        arm_dof: np.ndarray,
        site: int,
        arm_act: np.ndarray,
        finger_act: np.ndarray,
        home_qpos: np.ndarray,
    ):
        self.model, self.site = model, site
        self.arm_qpos, self.arm_dof, self.arm_act, self.finger_act = arm_qpos, arm_dof, arm_act, finger_act
        self.home_qpos = home_qpos
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        n = len(arm_dof)
        self._jac = np.zeros((6, n))  # arm columns of [jacp; jacr]
        self._gram = np.zeros((6, 6))  # J J^T + lambda^2 I, then its Cholesky factor
        self._err = np.zeros(6)
        self._jn = np.zeros(6)
        self._y = np.zeros(6)
        self._jty = np.zeros(n)
        lo, hi = model.actuator_ctrlrange[arm_act].T
        self._lo, self._hi = lo.copy(), hi.copy()

    def apply(self, data: mujoco.MjData, action: np.ndarray) -> None:
        """Write servo targets for `action` (7,), already clipped to [-1, 1], into `data.ctrl`."""
        err, jac, gram = self._err, self._jac, self._gram
        err[:3] = POS_STEP * action[:3]  # twist to the goal
        err[3:] = ROT_STEP * action[3:6]
        mujoco.mj_jacSite(self.model, data, self._jacp, self._jacr, self.site)
        jac[:3] = self._jacp[:, self.arm_dof]
        jac[3:] = self._jacr[:, self.arm_dof]
        mujoco.mju_mulMatMatT(gram, jac, jac)
        gram[np.diag_indices(6)] += DAMPING**2
        mujoco.mju_cholFactor(gram, 0.0)
        q = data.qpos[self.arm_qpos]
        n = NULLSPACE_GAIN * (self.home_qpos - q)
        mujoco.mju_mulMatVec(self._jn, jac, n)
        mujoco.mju_cholSolve(self._y, gram, err - self._jn)
        mujoco.mju_mulMatTVec(self._jty, jac, self._y)
        dq = n + self._jty
        data.ctrl[self.arm_act] = np.clip(q + dq, self._lo, self._hi)
        half_width = robot.FINGER_OPEN * (1.0 - action[6]) / 2.0
        data.ctrl[self.finger_act] = [half_width, -half_width]


def ee_quat(data: mujoco.MjData, site: int) -> np.ndarray:
    return geometry.quat_from_mat(data.site_xmat[site].reshape(3, 3))
