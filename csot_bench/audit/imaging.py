"""Rendered crops of factor values and the image distance between two values of one factor.

A probe episode (one train episode with the target in the middle of the table, every continuous factor at the
centre of its train range) is rendered from the third-person camera with one factor set to a value; the crop is
the pixels showing what the factor acts on (the table, the wall or the target object; the whole frame for light
and camera). Two values of a factor are compared on the union of their crops:

    pixel(a, b) = mean over the crop of |I_a - I_b| (0..255 units, averaged over the RGB channels)
    stats(a, b) = mean over channels of |mean_a - mean_b| + |std_a - std_b| on the crop (0..255 units)
    distance(a, b) = min(pixel, stats)

`pixel` alone calls a shifted copy of one texture different; `stats` alone calls a different pattern of the same
colours equal; a value counts as unseen when it is far from every train value in both senses.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from csot_bench.factors import pools
from csot_bench.spec import EpisodeSpec, ObjectSpec, SceneSpec

PROBE_SIZE = 96
"""Side in pixels of the probe renders."""
CROP_TABLE, CROP_WALL, CROP_TARGET = 1, 2, 3
"""Crop labels of the probe's geom label array."""


def _centre(bands) -> float:
    lo, hi = bands[0]
    return 0.5 * (lo + hi)


def probe_episode() -> EpisodeSpec:
    """The probe: a lift of a train canister at the table centre, no distractors, every continuous factor at
    the centre of its train range."""
    cat = pools.OBJECT_CATEGORIES["canister"]
    target = ObjectSpec(
        role="target",
        category="canister",
        shape=cat.shape,
        size=tuple(cat.size),
        scale=1.6,
        color="red",
        rgb=tuple(pools.COLORS["red"]),
        material=pools.MATERIAL_POOLS["train"][0],
        xy=(0.0, 0.0),
        yaw=0.0,
    )
    scene = SceneSpec(
        table_texture=pools.TEXTURES["table"]["train"][0],
        floor_texture=pools.FLOOR_TEXTURE,
        wall_texture=pools.TEXTURES["wall"]["train"][0],
        light_azimuth=_centre(pools.LIGHT["azimuth"]["train"]),
        light_elevation=_centre(pools.LIGHT["elevation"]["train"]),
        light_intensity=_centre(pools.LIGHT["intensity"]["train"]),
        light_tint=_centre(pools.LIGHT["tint"]["train"]),
        camera_azimuth=_centre(pools.CAMERA["azimuth"]["train"]),
        camera_elevation=_centre(pools.CAMERA["elevation"]["train"]),
        camera_distance=_centre(pools.CAMERA["distance"]["train"]),
    )
    return EpisodeSpec(
        suite="scene",
        split="train",
        level=0,
        task="lift",
        relation=None,
        instruction="lift the red canister",
        objects=(target,),
        scene=scene,
        seed=0,
        max_steps=100,
    )


class Prober:
    """Renders the probe episode with factor values changed in place (one compiled model, one GL context)."""

    def __init__(self, size: int = PROBE_SIZE):
        import mujoco

        from csot_bench.sim.renderer import Renderer
        from csot_bench.sim.scene import SceneModel

        self.base = probe_episode()
        self.scene = SceneModel(self.base, size)
        self.data = mujoco.MjData(self.scene.model)
        self.renderer = Renderer(size, size)
        self.renderer.bind(self.scene.model)
        labels = np.zeros(self.scene.model.ngeom, dtype=np.uint8)
        labels[self.scene.surface_geoms["table"]] = CROP_TABLE
        labels[self.scene.surface_geoms["wall"]] = CROP_WALL
        labels[self.scene.obj_geoms[0]] = CROP_TARGET
        self.labels = labels

    def render(self, scene: dict | None = None, target: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) float and crop labels (H, W) of the probe with `scene` / `target` fields replaced."""
        episode = self.base
        if scene:
            episode = dataclasses.replace(episode, scene=dataclasses.replace(episode.scene, **scene))
        if target:
            obj = dataclasses.replace(episode.objects[0], **target)
            episode = dataclasses.replace(episode, objects=(obj,))
        self.scene.apply(episode, self.data)
        rgb, mask, _ = self.renderer.render(self.data, self.scene.cam_ids["agentview"], self.labels)
        return rgb.astype(np.float32), mask

    def close(self) -> None:
        self.renderer.close()


@functools.cache
def prober() -> Prober:
    """One prober per process."""
    return Prober()


def distance(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], crop: int | None) -> dict:
    """`pixel`, `stats` and `distance` (see the module docstring) of renders `a` and `b` on crop label `crop`
    (None: the whole frame)."""
    (ia, ma), (ib, mb) = a, b
    sel = np.ones(ma.shape, bool) if crop is None else (ma == crop) | (mb == crop)
    if not sel.any():
        return {"pixel": 0.0, "stats": 0.0, "distance": 0.0}
    pa, pb = ia[sel], ib[sel]
    pixel = float(np.abs(pa - pb).mean())
    # statistics on each render's own crop (a texture's statistics do not depend on where the other one is)
    ca = ia[ma == crop] if crop is not None and (ma == crop).any() else pa
    cb = ib[mb == crop] if crop is not None and (mb == crop).any() else pb
    stats = float(np.abs(ca.mean(0) - cb.mean(0)).mean() + np.abs(ca.std(0) - cb.std(0)).mean())
    return {"pixel": pixel, "stats": stats, "distance": min(pixel, stats)}
