"""Offscreen RGB, depth and label-mask rendering with one GL context per env.

Why not `mujoco.Renderer` or robosuite's: the env swaps compiled models when an episode's object set changes, and
robosuite's contexts, when garbage-collected under hard resets, silently corrupt the live camera images (an EGL
context that is destroyed leaves no context current in the thread). Here one GL context lives as long as the env,
is made current before every frame, and each model gets its own MjrContext, freed explicitly when the model is
dropped. Shadows, reflections and the skybox are off: on llvmpipe they cost most of a frame.

A process forked after EGL was initialised (any rendering in the parent, even by an env closed since) inherits
an EGL display whose driver threads did not survive the fork: its first frame would wait for them forever.
Rendering in such a child raises a RuntimeError instead, naming the fix (start the workers with "spawn").
"""

from __future__ import annotations

import atexit
import os
import sys
import weakref

import mujoco
import numpy as np

_LIVE: weakref.WeakSet = weakref.WeakSet()
_ATEXIT_REGISTERED = False


def _close_all() -> None:
    """Free live renderers before mujoco's EGL display is terminated at exit (atexit runs last-in first-out)."""
    for renderer in list(_LIVE):
        renderer.close()


_EGL_INHERITED = False
"""True in a process forked from one that had initialised EGL (there, rendering would hang)."""

FORKED_AFTER_EGL_MESSAGE = (
    "this process was forked from one that had already rendered with EGL, and EGL does not survive a fork "
    "(with Mesa, rendering here would hang forever). Start the worker processes with the 'spawn' context instead: "
    'gym.make_vec(..., vectorization_mode="async", vector_kwargs={"context": "spawn"}), '
    'gymnasium.vector.AsyncVectorEnv(env_fns, context="spawn"), or '
    'multiprocessing.get_context("spawn") for a pool'
)


def _egl_initialised() -> bool:
    """Whether mujoco's EGL display exists in this process (created by the first GL context)."""
    egl = sys.modules.get("mujoco.egl")
    return _EGL_INHERITED or (egl is not None and getattr(egl, "EGL_DISPLAY", None) is not None)


def _after_fork_in_child() -> None:
    global _EGL_INHERITED
    _EGL_INHERITED = _egl_initialised()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def check_render_allowed() -> None:
    """Raise RuntimeError if rendering in this process would hang (forked after EGL was initialised)."""
    if _EGL_INHERITED:
        raise RuntimeError(FORKED_AFTER_EGL_MESSAGE)


_RENDER_FLAGS_OFF = (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION, mujoco.mjtRndFlag.mjRND_SKYBOX)


class Renderer:
    """Renders cameras of the bound model; `bind` switches models, keeping one MjrContext per model."""

    def __init__(self, width: int, height: int, max_geom: int = 400):
        self.width, self.height = width, height
        global _ATEXIT_REGISTERED
        check_render_allowed()
        self._gl = mujoco.GLContext(width, height)
        self._gl.make_current()
        if not _ATEXIT_REGISTERED:
            atexit.register(_close_all)
            _ATEXIT_REGISTERED = True
        _LIVE.add(self)
        self._max_geom = max_geom
        self._contexts: dict[int, tuple[mujoco.MjrContext, mujoco.MjvScene]] = {}
        self._model: mujoco.MjModel | None = None
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._viewport = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self._seg = np.empty((height, width, 3), dtype=np.uint8)
        self._depth = np.empty((height, width), dtype=np.float32)

    def bind(self, model: mujoco.MjModel) -> None:
        """Render `model` from now on (creates its GL resources on first use)."""
        check_render_allowed()
        self._gl.make_current()
        if id(model) not in self._contexts:
            if model.vis.global_.offwidth < self.width or model.vis.global_.offheight < self.height:
                raise ValueError(f"model offscreen buffer {model.vis.global_.offwidth}x{model.vis.global_.offheight} "
                                 f"is smaller than the {self.width}x{self.height} images")
            context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_50)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
            scene = mujoco.MjvScene(model, maxgeom=self._max_geom)
            for flag in _RENDER_FLAGS_OFF:
                scene.flags[flag] = 0
            self._contexts[id(model)] = (context, scene)
        self._model = model

    def release(self, model: mujoco.MjModel) -> None:
        """Free the GL resources of a model that will not be rendered again."""
        entry = self._contexts.pop(id(model), None)
        if entry is not None:
            self._gl.make_current()
            entry[0].free()
        if self._model is model:
            self._model = None

    def render(self, data: mujoco.MjData, camera_id: int, geom_labels: np.ndarray | None = None,
               depth: bool = False) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Render one camera: upright RGB uint8 (H, W, 3), and optionally labels uint8 (H, W) and depth (H, W) metres.

        `geom_labels` maps model geom id -> label; pixels showing no geom get label 0.
        """
        model = self._model
        if model is None:
            raise RuntimeError("Renderer.render called before bind(model)")
        check_render_allowed()
        self._gl.make_current()
        context, scene = self._contexts[id(model)]
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)  # each context has its own framebuffer
        self._camera.fixedcamid = camera_id
        mujoco.mjv_updateScene(model, data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
        mujoco.mjr_render(self._viewport, scene, context)
        mujoco.mjr_readPixels(self._rgb, self._depth if depth else None, self._viewport, context)
        rgb = self._rgb[::-1].copy()
        depth_m = None
        if depth:
            extent = model.stat.extent
            near, far = model.vis.map.znear * extent, model.vis.map.zfar * extent
            depth_m = (near / (1.0 - self._depth[::-1] * (1.0 - near / far))).astype(np.float32)
        mask = None
        if geom_labels is not None:
            scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
            scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
            mujoco.mjr_render(self._viewport, scene, context)
            scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 0
            scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
            mujoco.mjr_readPixels(self._seg, None, self._viewport, context)
            lut = np.zeros(scene.ngeom + 1, dtype=np.uint8)
            geom_type = mujoco.mjtObj.mjOBJ_GEOM
            for i in range(scene.ngeom):
                g = scene.geoms[i]
                if g.objtype == geom_type:
                    lut[i + 1] = geom_labels[g.objid]
            seg = self._seg[::-1].astype(np.int32)
            segid = seg[..., 0] + (seg[..., 1] << 8) + (seg[..., 2] << 16)
            mask = lut[np.clip(segid, 0, scene.ngeom)]
        return rgb, mask, depth_m

    def intrinsics(self, fovy_deg: float) -> np.ndarray:
        """Pinhole K (pixels, OpenCV convention) of a camera with vertical field of view `fovy_deg`."""
        f = 0.5 * self.height / np.tan(np.deg2rad(fovy_deg) / 2)
        return np.array([[f, 0, (self.width - 1) / 2], [0, f, (self.height - 1) / 2], [0, 0, 1]], dtype=np.float32)

    @staticmethod
    def extrinsics(data: mujoco.MjData, camera_id: int) -> np.ndarray:
        """world_from_camera (4, 4) with OpenCV camera axes (x right, y down, z forward)."""
        pose = np.eye(4, dtype=np.float32)
        pose[:3, :3] = data.cam_xmat[camera_id].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
        pose[:3, 3] = data.cam_xpos[camera_id]
        return pose

    def close(self) -> None:
        """Free every GL resource (idempotent)."""
        if self._gl is None:
            return
        if _EGL_INHERITED:  # a copy forked from the owner: its GL calls could hang; the owner frees the resources
            self._contexts.clear()
            self._gl = self._model = None
            return
        self._gl.make_current()
        for context, _ in self._contexts.values():
            context.free()
        self._contexts.clear()
        self._gl.free()
        self._gl = None
        self._model = None
