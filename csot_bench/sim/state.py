"""Read-only views of the simulator state that tasks (success predicates) and experts share."""

from __future__ import annotations

import mujoco
import numpy as np

from csot_bench.sim import geometry, robot, smallmath
from csot_bench.sim.scene import SceneModel

TABLE, FINGER1, FINGER2, HAND = -1, -2, -3, -4


class SimView:
    """Positions, velocities and contacts of the scene's objects, by object index (the episode's order)."""

    def __init__(self, scene: SceneModel, data: mujoco.MjData):
        self.scene, self.model, self.data = scene, scene.model, data
        entity = np.zeros(self.model.ngeom, dtype=np.int64)
        entity[scene.table_geom] = TABLE
        entity[scene.hand_geoms] = HAND
        entity[scene.finger_geoms[1]] = FINGER1
        entity[scene.finger_geoms[2]] = FINGER2
        for i, geoms in enumerate(scene.obj_geoms):
            entity[geoms] = i + 1
        self._entity = entity
        self._pairs: np.ndarray | None = None
        self.footprint = scene.footprint
        self.half_height = scene.top_height

    def invalidate(self) -> None:
        """Forget cached contacts (call after every physics step)."""
        self._pairs = None

    def _contact_entities(self) -> np.ndarray:
        if self._pairs is None:
            geoms = self.data.contact.geom[: self.data.ncon]
            self._pairs = self._entity[geoms] if len(geoms) else np.zeros((0, 2), dtype=np.int64)
        return self._pairs

    def touching(self, i: int, other: int) -> bool:
        """Whether object `i` touches `other`: another object index, or TABLE, FINGER1, FINGER2, HAND."""
        a, b = i + 1, (other + 1 if other >= 0 else other)
        pairs = self._contact_entities()
        return bool(np.any(((pairs[:, 0] == a) & (pairs[:, 1] == b)) | ((pairs[:, 0] == b) & (pairs[:, 1] == a))))

    def touching_only(self, i: int, allowed) -> bool:
        """Whether everything object `i` touches is in `allowed` (object indices, TABLE, FINGER1, FINGER2, HAND); an
        arm link is never in it. True when it touches nothing."""
        a = i + 1
        pairs = self._contact_entities()
        mine = pairs[(pairs[:, 0] == a) | (pairs[:, 1] == a)]
        others = np.where(mine[:, 0] == a, mine[:, 1], mine[:, 0])
        codes = {j + 1 if j >= 0 else j for j in allowed}
        return all(int(o) in codes for o in others)

    def touching_gripper(self, i: int) -> bool:
        return any(self.touching(i, part) for part in (FINGER1, FINGER2, HAND))

    def grasped(self, i: int) -> bool:
        """Both fingers touch object `i`."""
        return self.touching(i, FINGER1) and self.touching(i, FINGER2)

    def pinched(self, i: int, max_angle: float = np.deg2rad(45.0)) -> bool:
        """Object `i` is held between the fingers: each finger touches it with a contact whose normal is within
        `max_angle` of the fingers' closing axis (it presses on the finger's inner face, not rests on its top or
        side), and its centre lies between the two fingers along that axis."""
        c1 = self.data.geom_xpos[self.scene.finger_geoms[1]].mean(0)
        c2 = self.data.geom_xpos[self.scene.finger_geoms[2]].mean(0)
        axis = c2 - c1
        width = float(np.sqrt((axis * axis).sum()))
        if width < 1e-6:
            return False
        axis = axis / width
        between = float(((self.pos(i) - c1) * axis).sum())
        if not 0.0 < between < width:
            return False
        n = self.data.ncon
        entities = self._contact_entities()
        normals = self.data.contact.frame[:n, :3]
        along = np.abs((normals * axis).sum(1)) >= np.cos(max_angle)
        mine = (entities[:, 0] == i + 1) | (entities[:, 1] == i + 1)
        return all(bool(np.any(mine & along & ((entities == f).any(1)))) for f in (FINGER1, FINGER2))

    def pos(self, i: int) -> np.ndarray:
        return self.data.xpos[self.scene.obj_bodies[i]]

    def quat(self, i: int) -> np.ndarray:
        return self.data.xquat[self.scene.obj_bodies[i]]

    def bottom(self, i: int) -> float:
        """Height of the object's lowest point above the table when upright (m)."""
        return float(self.pos(i)[2] - self.scene.rest_height[i])

    def top(self, i: int) -> float:
        return float(self.pos(i)[2] + self.half_height[i])

    def speed(self, i: int) -> tuple[float, float]:
        """(linear m/s, angular rad/s) speed of object `i`."""
        adr = self.scene.obj_dof[i]
        qvel = self.data.qvel[adr : adr + 6]
        return smallmath.norm(qvel[:3]), smallmath.norm(qvel[3:])

    def settled(self, i: int, lin: float = 0.03, ang: float = 0.5) -> bool:
        v, w = self.speed(i)
        return v < lin and w < ang

    def tilt(self, i: int) -> float:
        return geometry.tilt_angle(self.quat(i))

    def ee_pos(self) -> np.ndarray:
        return self.data.site_xpos[self.scene.grip_site]

    def ee_quat(self) -> np.ndarray:
        return geometry.quat_from_mat(self.data.site_xmat[self.scene.grip_site].reshape(3, 3))

    def ee_speed(self) -> float:
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self.scene.grip_site, vel, 0)
        return smallmath.norm(vel[3:])

    def gripper_width(self) -> float:
        q = self.data.qpos[self.scene.finger_qpos]
        return float(q[0] - q[1])

    def joint_pos(self) -> np.ndarray:
        return self.data.qpos[self.scene.arm_qpos]

    def proprio(self) -> np.ndarray:
        """The 15-D proprioception of `csot_bench.labels.PROPRIO_LAYOUT`."""
        return np.concatenate([self.ee_pos(), self.ee_quat(), [self.gripper_width()], self.joint_pos()]).astype(np.float32)

    _BAD = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)

    def instability_count(self) -> int:
        """How many times MuJoCo has flagged (and reset) a diverged state in this episode."""
        return sum(int(self.data.warning[w].number) for w in self._BAD)

    def unstable(self, count_before: int) -> bool:
        """Whether the simulation diverged since `instability_count()` was `count_before`: MuJoCo flagged a bad
        position, velocity or acceleration (and reset the state), or the state is no longer finite."""
        d = self.data
        return self.instability_count() > count_before or not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all())

    @property
    def finger_open(self) -> float:
        return 2 * robot.FINGER_OPEN
