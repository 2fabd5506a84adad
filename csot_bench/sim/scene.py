"""The tabletop scene: what needs a model compile (`SceneModel`, from an episode's build key) kept apart from what
changes in place each reset (`SceneModel.apply`: poses, textures, lights, camera, colours, materials).

Frame: the table top is z = 0 with its centre at the origin; the robot base stands at x = -0.56 facing +x.
"""

from __future__ import annotations

import mujoco
import numpy as np

from csot_bench import labels
from csot_bench.factors import pools
from csot_bench.sim import geometry, robot, smallmath
from csot_bench.sim.assets import TEXTURE_SIZE, texture_rgb
from csot_bench.sim.shapes import add_shape
from csot_bench.spec import EpisodeSpec

TIMESTEP = 0.002
"""Physics timestep (s)."""
CONTROL_HZ = 20
SUBSTEPS = int(round(1.0 / (CONTROL_HZ * TIMESTEP)))
ROBOT_BASE = np.array([-0.56, 0.0, 0.0])
TABLE_HALF = (0.45, 0.6, 0.4)
FLOOR_Z = -0.8
CAMERA_LOOKAT = np.array([-0.04, 0.0, 0.0])
CAMERA_FOVY = 50.0
SIDEVIEW_POS = np.array([-0.05, 0.95, 0.55])
MAX_OBJECTS = 8
ARM_BODIES = {"link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "right_hand", "base"}


def _texture_names() -> list[tuple[str, str]]:
    return [
        (surface, name)
        for surface, splits in pools.TEXTURES.items()
        for split in pools.SPLITS
        for name in splits[split]
    ]


class SceneModel:
    """One compiled scene for a build key, with the ids and lookup tables the env, tasks and experts need."""

    def __init__(self, episode: EpisodeSpec, image_size: int):
        spec = mujoco.MjSpec()
        spec.compiler.degree = False
        spec.option.timestep = TIMESTEP
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        # Several contacts per convex pair: with one, a can standing on a plate or a bottle on the table tips over.
        spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_MULTICCD
        spec.visual.global_.offwidth = spec.visual.global_.offheight = max(image_size, 64)
        spec.visual.quality.shadowsize = 0
        spec.visual.map.znear = 0.01
        spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
        spec.visual.headlight.diffuse = [0.25, 0.25, 0.25]
        spec.visual.headlight.specular = [0.0, 0.0, 0.0]
        self.texture_materials: dict[tuple[str, str], str] = {}
        for surface, name in _texture_names():
            tex = spec.add_texture(
                name=f"tex_{surface}_{name}",
                type=mujoco.mjtTexture.mjTEXTURE_2D,
                width=TEXTURE_SIZE,
                height=TEXTURE_SIZE,
                nchannel=3,
            )
            tex.data = texture_rgb(name)
            repeat = {"table": (2, 2), "floor": (6, 6), "wall": (4, 3)}[surface]
            spec.add_material(name=f"mat_{surface}_{name}", textures=["", tex.name], texrepeat=repeat, specular=0.1)
            self.texture_materials[(surface, name)] = f"mat_{surface}_{name}"

        world = spec.worldbody
        G = mujoco.mjtGeom
        first = {s: self.texture_materials[(s, pools.TEXTURES[s]["train"][0])] for s in pools.TEXTURES}
        world.add_geom(
            name="floor", type=G.mjGEOM_PLANE, size=[3, 3, 3.0], pos=[0, 0, FLOOR_Z], material=first["floor"]
        )
        world.add_geom(
            name="wall", type=G.mjGEOM_BOX, size=[0.02, 3, 1.5], pos=[-1.5, 0, FLOOR_Z + 1.5], material=first["wall"]
        )
        world.add_geom(
            name="side_wall",
            type=G.mjGEOM_BOX,
            size=[3, 0.02, 1.5],
            pos=[0, -2.0, FLOOR_Z + 1.5],
            material=first["wall"],
        )
        table = world.add_geom(
            name="table", type=G.mjGEOM_BOX, size=list(TABLE_HALF), pos=[0, 0, -TABLE_HALF[2]], material=first["table"]
        )
        table.contype, table.conaffinity = robot.WORLD_CONTYPE, robot.WORLD_CONTYPE | robot.ROBOT_CONTYPE
        table.condim, table.friction = 3, [1.0, 0.005, 0.0001]
        world.add_geom(
            name="pedestal",
            type=G.mjGEOM_CYLINDER,
            size=[0.1, (0.0 - FLOOR_Z) / 2, 0],
            pos=[ROBOT_BASE[0], 0, FLOOR_Z / 2],
            rgba=[0.2, 0.2, 0.22, 1],
        )
        for geom in (world.geoms[0], world.geoms[1], world.geoms[2], world.geoms[4]):
            geom.contype = geom.conaffinity = 0
        world.geoms[0].conaffinity = robot.WORLD_CONTYPE  # the floor holds objects that leave the table, not the robot
        world.add_light(
            name="key",
            directional=True,
            castshadow=False,
            pos=[0, 0, 2],
            dir=[0, 0, -1],
            diffuse=[0.7] * 3,
            specular=[0.5] * 3,  # strong enough for the objects' materials to show (pools.MATERIALS)
        )
        world.add_camera(name="agentview", pos=[1, 0, 0.6], fovy=CAMERA_FOVY)
        world.add_camera(
            name="sideview",
            pos=list(SIDEVIEW_POS),
            quat=list(geometry.look_at_quat(SIDEVIEW_POS, CAMERA_LOOKAT)),
            fovy=CAMERA_FOVY,
        )

        base = world.add_frame(pos=list(ROBOT_BASE))
        base.attach_body(robot.panda_spec().body("base"), "robot/", "")

        if len(episode.objects) > MAX_OBJECTS:
            raise ValueError(f"an episode holds at most {MAX_OBJECTS} objects, got {len(episode.objects)}")
        for i, obj in enumerate(episode.objects):
            body = world.add_body(name=f"obj{i}")
            body.add_freejoint(name=f"obj{i}_joint")
            spec.add_material(name=f"obj{i}_mat")
            add_shape(spec, body, obj.shape, obj.size, obj.scale, material=f"obj{i}_mat")

        self.model = spec.compile()
        self._index(episode)

    def _index(self, episode: EpisodeSpec) -> None:
        m = self.model
        name = lambda kind, i: mujoco.mj_id2name(m, kind, i) or ""  # noqa: E731
        self.arm_qpos = np.array([m.jnt_qposadr[m.joint(f"robot/{j}").id] for j in robot.ARM_JOINTS])
        self.arm_dof = np.array([m.jnt_dofadr[m.joint(f"robot/{j}").id] for j in robot.ARM_JOINTS])
        self.finger_qpos = np.array([m.jnt_qposadr[m.joint(f"robot/finger_joint{k}").id] for k in (1, 2)])
        self.arm_act = np.array([m.actuator(f"robot/servo_{j}").id for j in robot.ARM_JOINTS])
        self.finger_act = np.array([m.actuator(f"robot/servo_finger_joint{k}").id for k in (1, 2)])
        self.grip_site = m.site("robot/grip_site").id
        self.eef_body = m.body("robot/eef").id
        self.table_geom = m.geom("table").id
        self.surface_geoms = {
            "table": [self.table_geom],
            "floor": [m.geom("floor").id],
            "wall": [m.geom("wall").id, m.geom("side_wall").id],
        }
        self.material_ids = {key: m.material(mat).id for key, mat in self.texture_materials.items()}
        self.key_light = m.light("key").id
        self.cam_ids = {c: m.camera(c).id for c in ("agentview", "sideview")}
        self.cam_ids["wrist"] = m.camera("robot/eye_in_hand").id
        self.obj_bodies = np.array([m.body(f"obj{i}").id for i in range(len(episode.objects))], dtype=int)
        self.obj_qpos = np.array(
            [m.jnt_qposadr[m.joint(f"obj{i}_joint").id] for i in range(len(episode.objects))], dtype=int
        )
        self.obj_dof = np.array(
            [m.jnt_dofadr[m.joint(f"obj{i}_joint").id] for i in range(len(episode.objects))], dtype=int
        )
        self.obj_mats = np.array([m.material(f"obj{i}_mat").id for i in range(len(episode.objects))], dtype=int)
        self.obj_geoms = [np.flatnonzero(m.geom_bodyid == b) for b in self.obj_bodies]

        role_label = {"target": labels.TARGET, "reference": labels.REFERENCE, "distractor": labels.DISTRACTOR}
        self.geom_labels = np.zeros(m.ngeom, dtype=np.uint8)
        self.hand_geoms, self.finger_geoms = [], {1: [], 2: []}
        for g in range(m.ngeom):
            body = name(mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
            if body.startswith("robot/"):
                local = body[len("robot/") :]
                self.geom_labels[g] = labels.ARM if local in ARM_BODIES else labels.HAND
                if local not in ARM_BODIES:
                    self.hand_geoms.append(g)
                for k, finger in ((1, "leftfinger"), (2, "rightfinger")):
                    if local in (finger, f"finger_joint{k}_tip"):
                        self.finger_geoms[k].append(g)
        for obj, geoms in zip(episode.objects, self.obj_geoms):
            self.geom_labels[geoms] = role_label[obj.role]
        self.hand_geom_set = frozenset(self.hand_geoms)

        # Extents of each object in its body frame (upright, any yaw): rest height, top and footprint radius.
        self.rest_height = np.zeros(len(episode.objects))
        self.top_height = np.zeros(len(episode.objects))
        self.footprint = np.zeros(len(episode.objects))
        self.half_xy = np.zeros((len(episode.objects), 2))
        for i, geoms in enumerate(self.obj_geoms):
            points = np.concatenate([self._geom_points(g) for g in geoms])
            self.rest_height[i] = -points[:, 2].min()
            self.top_height[i] = points[:, 2].max()
            self.footprint[i] = np.linalg.norm(points[:, :2], axis=1).max()
            self.half_xy[i] = np.abs(points[:, :2]).max(0)
        self.home_qpos = robot.HOME_QPOS.copy()

    def _geom_points(self, g: int) -> np.ndarray:
        """Points bounding geom `g` in its body's frame: mesh vertices, or the corners of its bounding box."""
        m = self.model
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = m.geom_dataid[g]
            start = m.mesh_vertadr[mesh]
            local = m.mesh_vert[start : start + m.mesh_vertnum[mesh]]
        else:
            center, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
            signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
            local = center + signs * half
        return smallmath.rotate_rows(local, geometry.mat_from_quat(m.geom_quat[g])) + m.geom_pos[g]

    def apply(self, episode: EpisodeSpec, data: mujoco.MjData) -> None:
        """Reset `data` and set every in-place factor of `episode` (the model's build key must match)."""
        m = self.model
        mujoco.mj_resetData(m, data)
        data.qpos[self.arm_qpos] = self.home_qpos
        data.qpos[self.finger_qpos] = [robot.FINGER_OPEN, -robot.FINGER_OPEN]
        data.ctrl[self.arm_act] = self.home_qpos
        data.ctrl[self.finger_act] = [robot.FINGER_OPEN, -robot.FINGER_OPEN]
        for i, obj in enumerate(episode.objects):
            adr = self.obj_qpos[i]
            data.qpos[adr : adr + 3] = [obj.xy[0], obj.xy[1], self.rest_height[i] + 0.0005]
            data.qpos[adr + 3 : adr + 7] = geometry.yaw_quat(obj.yaw)
            mat = self.obj_mats[i]
            specular, shininess, albedo = pools.MATERIALS[obj.material]
            m.mat_rgba[mat] = [*(albedo * np.asarray(obj.rgb)), 1.0]
            m.mat_specular[mat], m.mat_shininess[mat] = specular, shininess
        scene = episode.scene
        for surface, texture in (
            ("table", scene.table_texture),
            ("floor", scene.floor_texture),
            ("wall", scene.wall_texture),
        ):
            m.geom_matid[self.surface_geoms[surface]] = self.material_ids[(surface, texture)]
        direction = -geometry.spherical_offset(scene.light_azimuth, scene.light_elevation, 1.0)
        m.light_dir[self.key_light] = direction
        m.light_pos[self.key_light] = -2.0 * direction
        tint = scene.light_tint
        m.light_diffuse[self.key_light] = np.clip(scene.light_intensity * np.array([1 + tint, 1.0, 1 - tint]), 0, 1.5)
        eye = CAMERA_LOOKAT + geometry.spherical_offset(
            scene.camera_azimuth, scene.camera_elevation, scene.camera_distance
        )
        cam = self.cam_ids["agentview"]
        m.cam_pos[cam] = eye
        m.cam_quat[cam] = geometry.look_at_quat(eye, CAMERA_LOOKAT)
        mujoco.mj_forward(m, data)
