"""CSOT Scene-axis factors on any MuJoCo model: sampling from the shared pools, build-time additions, in-place apply.

The pools, bands and levels are the core suites' (`csot_bench.factors.pools`); only where they land differs per
simulator, which a `SceneLayout` describes (table/floor geoms, look-at point, camera azimuth offset, distractor
region). Build time (`add_scene_elements`, on an MjSpec): every train and test surface texture as a material, a
key light, a third-person `agentview` camera, a `wrist` camera on the hand body, a visual backdrop wall, a goal
marker and `max_distractors` distractor slots (one free body per slot holding one geom per pool category).
Reset time (`SceneHandles.apply`, in place): materials, key light, camera pose, which slot shows which category
and where. Unused slots and categories are disabled (no contacts, hidden geom group, gravity compensated).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from csot_bench.factors import pools
from csot_bench.sim import geometry, smallmath
from csot_bench.sim.assets import TEXTURE_SIZE, texture_rgb
from csot_bench.sim.shapes import add_shape, footprint

PREFIX = "csot_"
HIDDEN_GROUP = 3
"""Geom group the renderer does not draw (it draws groups 0-2)."""
DISTRACTOR_MASS = 0.03
CAMERA_FOVY = 50.0
WRIST_FOVY = 75.0
NEAR_CLIP, FAR_CLIP = 0.01, 30.0
"""Near and far clip planes of every camera (m): the wrist camera is a few centimetres from the fingers."""


@dataclass(frozen=True)
class SceneLayout:
    """Where the scene factors land in one simulator's scene (world frame of that simulator)."""

    table_geoms: tuple[str, ...]
    """Names of the visible table geoms whose material is swapped (`body:<name>` = every visible geom of a body)."""
    floor_geoms: tuple[str, ...]
    table_z: float
    """Height of the table top (m)."""
    lookat: tuple[float, float, float]
    """Point the third-person camera looks at."""
    azimuth_offset: float
    """World azimuth (deg) of the pools' camera azimuth 0 (the camera faces the robot across the table)."""
    wall_pos: tuple[float, float, float]
    wall_size: tuple[float, float, float]
    distractor_region: tuple[tuple[float, float], tuple[float, float]]
    """((x_lo, x_hi), (y_lo, y_hi)) where distractor centres are drawn."""
    hand_body: str
    """Body the wrist camera rides on."""
    wrist_eye: tuple[float, float, float]
    """Wrist camera offset from the hand in the world frame at the nominal (pointing-down) hand orientation."""
    wrist_target: tuple[float, float, float]
    """Offset from the hand of the point the wrist camera looks at."""


@dataclass(frozen=True)
class DistractorSpec:
    category: str
    color: str
    rgb: tuple[float, float, float]
    xy: tuple[float, float]
    yaw: float


@dataclass(frozen=True)
class SceneFactors:
    """Scene-axis values of one external episode (the core `SceneSpec` fields plus the placed distractors)."""

    table_texture: str
    floor_texture: str
    wall_texture: str
    light_azimuth: float
    light_elevation: float
    light_intensity: float
    light_tint: float
    camera_azimuth: float
    camera_elevation: float
    camera_distance: float
    distractors: tuple[DistractorSpec, ...] = ()

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> SceneFactors:
        ds = tuple(DistractorSpec(**{**x, "rgb": tuple(x["rgb"]), "xy": tuple(x["xy"])}) for x in d.get("distractors", ()))
        return cls(**{**d, "distractors": ds})

    def flat(self) -> dict:
        out = {f"scene.{k}": v for k, v in asdict(self).items() if k != "distractors"}
        out["scene.distractors"] = len(self.distractors)
        return out


def _band(rng: np.random.Generator, table: dict, shifted: bool, level: int) -> float:
    bands = table[level] if shifted else table["train"]
    lo, hi = bands[rng.integers(len(bands))]
    return float(rng.uniform(lo, hi))


def max_distractors(split: str, level: int) -> int:
    return pools.DISTRACTOR_COUNT[level if split == "test" else "train"][1]


def distractor_pool(split: str) -> tuple[str, ...]:
    return pools.DISTRACTOR_POOLS[split]


def sample_factors(rng: np.random.Generator, split: str, level: int) -> tuple[SceneFactors, list[tuple[str, str]]]:
    """Draw textures, light and camera from the split's pools, and the distractors' (category, colour) to place.

    `split="test"` draws the held-out pools and the bands of severity `level`; train ignores `level`.
    """
    shifted = split == "test"
    key = "test" if shifted else "train"
    tex = {s: pools.TEXTURES[s][key] for s in pools.TEXTURES}
    lo, hi = pools.DISTRACTOR_COUNT[level if shifted else "train"]
    names = pools.DISTRACTOR_POOLS[key]
    chosen = []
    for _ in range(int(rng.integers(lo, hi + 1))):
        color = pools.DISTRACTOR_COLORS[rng.integers(len(pools.DISTRACTOR_COLORS))]
        chosen.append((names[rng.integers(len(names))], color))
    factors = SceneFactors(
        table_texture=tex["table"][rng.integers(len(tex["table"]))],
        floor_texture=tex["floor"][rng.integers(len(tex["floor"]))],
        wall_texture=tex["wall"][rng.integers(len(tex["wall"]))],
        light_azimuth=_band(rng, pools.LIGHT["azimuth"], shifted, level),
        light_elevation=_band(rng, pools.LIGHT["elevation"], shifted, level),
        light_intensity=_band(rng, pools.LIGHT["intensity"], shifted, level),
        light_tint=_band(rng, pools.LIGHT["tint"], shifted, level),
        camera_azimuth=_band(rng, pools.CAMERA["azimuth"], shifted, level),
        camera_elevation=_band(rng, pools.CAMERA["elevation"], shifted, level),
        camera_distance=_band(rng, pools.CAMERA["distance"], shifted, level),
    )
    return factors, chosen


def place_distractors(rng: np.random.Generator, chosen: list[tuple[str, str]], region, keep_out: np.ndarray,
                      clearance: float = 0.1, tries: int = 200) -> tuple[DistractorSpec, ...]:
    """Positions for the chosen distractors in `region`, `clearance` m (plus footprints) clear of the `keep_out`
    points (K, 2) of the task and of each other; a distractor with no free spot after `tries` is dropped."""
    placed: list[tuple[np.ndarray, float]] = []
    out = []
    keep_out = np.asarray(keep_out, dtype=float).reshape(-1, 2)
    for category, color in chosen:
        cat = pools.DISTRACTORS[category]
        r = footprint(cat.shape, cat.size, 1.0)
        yaw = float(rng.uniform(-np.pi, np.pi))
        for _ in range(tries):
            xy = np.array([rng.uniform(*region[0]), rng.uniform(*region[1])])
            if len(keep_out) and np.min(np.linalg.norm(keep_out - xy, axis=1)) < clearance + r:
                continue
            if any(smallmath.norm(p - xy) < r + q + 0.03 for p, q in placed):
                continue
            placed.append((xy, r))
            out.append(DistractorSpec(category, color, tuple(pools.DISTRACTOR_RGB[color]), (float(xy[0]), float(xy[1])), yaw))
            break
    return tuple(out)


def add_scene_elements(spec: mujoco.MjSpec, layout: SceneLayout, split: str, n_slots: int, goal_marker: bool) -> None:
    """Add the CSOT scene elements to a simulator's MjSpec (before compiling)."""
    for surface in ("table", "floor", "wall"):
        repeat = {"table": (2, 2), "floor": (6, 6), "wall": (4, 3)}[surface]
        for name in (*pools.TEXTURES[surface]["train"], *pools.TEXTURES[surface]["test"]):
            tex = spec.add_texture(name=f"{PREFIX}tex_{surface}_{name}", type=mujoco.mjtTexture.mjTEXTURE_2D,
                                   width=TEXTURE_SIZE, height=TEXTURE_SIZE, nchannel=3)
            tex.data = texture_rgb(name)
            spec.add_material(name=f"{PREFIX}mat_{surface}_{name}", textures=["", tex.name], texrepeat=repeat, specular=0.1)
    world = spec.worldbody
    G = mujoco.mjtGeom
    wall = world.add_geom(name=f"{PREFIX}wall", type=G.mjGEOM_BOX, size=list(layout.wall_size), pos=list(layout.wall_pos))
    wall.contype = wall.conaffinity = 0
    world.add_light(name=f"{PREFIX}key", directional=True, castshadow=False, pos=[0, 0, 3], dir=[0, 0, -1],
                    diffuse=[0.7] * 3, specular=[0.1] * 3)
    world.add_camera(name=f"{PREFIX}agentview", pos=[2, 0, 1], fovy=CAMERA_FOVY)
    spec.body(layout.hand_body).add_camera(name=f"{PREFIX}wrist", fovy=WRIST_FOVY)
    if goal_marker:
        marker = world.add_body(name=f"{PREFIX}goal", pos=[0, 0, -5])
        g = marker.add_geom(name=f"{PREFIX}goal_geom", type=G.mjGEOM_SPHERE, size=[0.02, 0, 0], rgba=[0.9, 0.1, 0.1, 1])
        g.contype = g.conaffinity = 0
    for k in range(n_slots):
        body = world.add_body(name=f"{PREFIX}distractor{k}", pos=[10 + k, 10, -5], gravcomp=1.0)
        body.add_freejoint(name=f"{PREFIX}distractor{k}_joint")
        body.mass, body.inertia, body.explicitinertial = DISTRACTOR_MASS, [4e-6] * 3, True
        for category in distractor_pool(split):
            cat = pools.DISTRACTORS[category]
            mat = f"{PREFIX}d{k}_{category}_mat"
            spec.add_material(name=mat)
            sub = body.add_body(name=f"{PREFIX}d{k}_{category}")  # a child frame per category, so meshes get unique names
            for geom in add_shape(spec, sub, cat.shape, cat.size, 1.0, material=mat):
                geom.contype = geom.conaffinity = 0
                geom.group = HIDDEN_GROUP
                geom.density = 0.0


class SceneHandles:
    """Ids of the CSOT scene elements in a compiled model, and the in-place apply of a `SceneFactors`."""

    def __init__(self, model: mujoco.MjModel, layout: SceneLayout, split: str, n_slots: int):
        m = self.model = model
        self.layout, self.split, self.n_slots = layout, split, n_slots
        self.surface_geoms = {"table": self._geoms(layout.table_geoms), "floor": self._geoms(layout.floor_geoms),
                              "wall": [m.geom(f"{PREFIX}wall").id]}
        self.materials = {(s, n): m.material(f"{PREFIX}mat_{s}_{n}").id for s in ("table", "floor", "wall")
                          for n in (*pools.TEXTURES[s]["train"], *pools.TEXTURES[s]["test"])}
        self.key_light = m.light(f"{PREFIX}key").id
        self.agentview = m.camera(f"{PREFIX}agentview").id
        self.wrist = m.camera(f"{PREFIX}wrist").id
        self.goal_body = m.body(f"{PREFIX}goal").id if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{PREFIX}goal") >= 0 else -1
        self.goal_geoms = np.flatnonzero(m.geom_bodyid == self.goal_body) if self.goal_body >= 0 else np.zeros(0, int)
        self.slot_bodies = [m.body(f"{PREFIX}distractor{k}").id for k in range(n_slots)]
        self.slot_qpos = [m.jnt_qposadr[m.joint(f"{PREFIX}distractor{k}_joint").id] for k in range(n_slots)]
        self.slot_dof = [m.jnt_dofadr[m.joint(f"{PREFIX}distractor{k}_joint").id] for k in range(n_slots)]
        self.slot_geoms = {(k, c): np.flatnonzero(m.geom_bodyid == m.body(f"{PREFIX}d{k}_{c}").id)
                           for k in range(n_slots) for c in distractor_pool(split)}
        self.distractor_geoms = np.concatenate([g for g in self.slot_geoms.values()]) if self.slot_geoms else np.zeros(0, int)
        self.set_clip_planes()
        self.rest = {c: self._rest_height(self.slot_geoms[(0, c)]) for c in distractor_pool(split)} if n_slots else {}

    def set_clip_planes(self, near: float = NEAR_CLIP, far: float = FAR_CLIP) -> None:
        """Clip planes in metres (MuJoCo scales them by the model extent, which the far parked slots inflate)."""
        extent = float(self.model.stat.extent)
        self.model.vis.map.znear, self.model.vis.map.zfar = near / extent, far / extent

    def _geoms(self, names: tuple[str, ...]) -> list[int]:
        m, out = self.model, []
        for name in names:
            if name.startswith("body:"):
                body = m.body(name[5:]).id
                out += [g for g in np.flatnonzero(m.geom_bodyid == body) if m.geom_group[g] <= 2]
            else:
                out.append(m.geom(name).id)
        return out

    def _rest_height(self, geoms: np.ndarray) -> float:
        m = self.model
        lows = []
        for g in geoms:
            half = m.geom_aabb[g, 3:]
            corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half + m.geom_aabb[g, :3]
            lows.append((smallmath.rotate_rows(corners, geometry.mat_from_quat(m.geom_quat[g])) + m.geom_pos[g])[:, 2].min())
        return -float(min(lows))

    def set_wrist_camera(self, data: mujoco.MjData) -> None:
        """Fix the wrist camera in the hand frame from the hand's current (nominal) pose: upright, looking ahead-down."""
        m, lay = self.model, self.layout
        body = m.cam_bodyid[self.wrist]
        hand_pos, hand_rot = data.xpos[body], data.xmat[body].reshape(3, 3)
        eye = hand_pos + np.asarray(lay.wrist_eye)
        world_quat = geometry.look_at_quat(eye, hand_pos + np.asarray(lay.wrist_target))
        m.cam_pos[self.wrist] = smallmath.matvec(hand_rot.T, eye - hand_pos)
        m.cam_quat[self.wrist] = geometry.quat_mul(geometry.quat_conj(geometry.quat_from_mat(hand_rot)), world_quat)

    def park_distractors(self, data: mujoco.MjData) -> None:
        """Disable every slot: no contacts, hidden, floating without gravity far from the scene."""
        m = self.model
        for k in range(self.n_slots):
            m.body_gravcomp[self.slot_bodies[k]] = 1.0
            adr, dof = self.slot_qpos[k], self.slot_dof[k]
            data.qpos[adr : adr + 7] = [10 + k, 10, -5, 1, 0, 0, 0]
            data.qvel[dof : dof + 6] = 0
        g = self.distractor_geoms
        m.geom_contype[g] = m.geom_conaffinity[g] = 0
        m.geom_group[g] = HIDDEN_GROUP

    def apply(self, factors: SceneFactors, data: mujoco.MjData) -> None:
        """Set materials, key light, camera pose and distractors of `factors` in place (then call mj_forward)."""
        m, lay = self.model, self.layout
        for surface, name in (("table", factors.table_texture), ("floor", factors.floor_texture), ("wall", factors.wall_texture)):
            m.geom_matid[self.surface_geoms[surface]] = self.materials[(surface, name)]
            m.geom_rgba[self.surface_geoms[surface]] = 1.0  # the native rgba would tint the texture
        direction = -geometry.spherical_offset(factors.light_azimuth + lay.azimuth_offset, factors.light_elevation, 1.0)
        m.light_dir[self.key_light] = direction
        m.light_pos[self.key_light] = np.asarray(lay.lookat) - 2.0 * direction
        tint = factors.light_tint
        m.light_diffuse[self.key_light] = np.clip(factors.light_intensity * np.array([1 + tint, 1.0, 1 - tint]), 0, 1.5)
        lookat = np.asarray(lay.lookat)
        eye = lookat + geometry.spherical_offset(factors.camera_azimuth + lay.azimuth_offset, factors.camera_elevation,
                                                 factors.camera_distance)
        m.cam_pos[self.agentview] = eye
        m.cam_quat[self.agentview] = geometry.look_at_quat(eye, lookat)
        self.park_distractors(data)
        if len(factors.distractors) > self.n_slots:
            raise ValueError(f"{len(factors.distractors)} distractors but the model has {self.n_slots} slots")
        for k, d in enumerate(factors.distractors):
            if (k, d.category) not in self.slot_geoms:
                raise ValueError(f"distractor {d.category!r} is not in the {self.split} pool {distractor_pool(self.split)}")
            g = self.slot_geoms[(k, d.category)]
            m.geom_contype[g], m.geom_conaffinity[g], m.geom_group[g] = 1, 1, 0
            m.mat_rgba[m.geom_matid[g]] = [*d.rgb, 1.0]
            m.body_gravcomp[self.slot_bodies[k]] = 0.0
            adr = self.slot_qpos[k]
            data.qpos[adr : adr + 3] = [d.xy[0], d.xy[1], lay.table_z + self.rest[d.category] + 0.001]
            data.qpos[adr + 3 : adr + 7] = geometry.yaw_quat(d.yaw)

    def set_goal(self, pos) -> None:
        if self.goal_body >= 0:
            self.model.body_pos[self.goal_body] = pos
