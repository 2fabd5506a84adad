"""CSOTEnv: what every CSOT-Bench environment has in common, core suites and external scenes alike.

## Constructor keywords (validated on construction; a bad value raises ValueError naming the valid ones)
- `split`: `"train"` (the fine-tuning distribution) or `"test"` (shifted, severity `level` 1-3).
- `level`: the int 1, 2 or 3 (test severity; train episodes ignore it); a bool or float is refused.
- `image_size`: side S of the square images, an int in [16, 1024].
- `cameras`: a list or tuple of distinct names of the cameras to render (each env lists its `CAMERAS`).
- `obs_mode`: `"rgb"` (images, masks, proprioception, instruction), `"rgbd"` (adds `<cam>_depth`,
  `<cam>_intrinsics` and `<cam>_extrinsics`) or `"state"` (a flat privileged float32 vector, no rendering).
- `render_mode`: None or `"rgb_array"` (`render()` returns the agentview image).

## Image observations (`obs_mode` "rgb" and "rgbd")
For each camera: `<cam>_rgb` (S, S, 3) uint8, upright; `<cam>_mask` (S, S) uint8 labels 0 background, 1 arm,
2 hand, 3 target, 4 reference, 5 distractor (training supervision; evaluation withholds them from agents, see
`csot_bench.wrappers.DropMasks`); with rgbd `<cam>_depth` (S, S) float32 metres along the optical axis,
`<cam>_intrinsics` (3, 3) float32 pinhole K in pixels and `<cam>_extrinsics` (4, 4) float32 world_from_camera,
both in the OpenCV convention. Then `proprio` (float32, env-specific) and `instruction` (a string).

## Episodes, state and pickling
`info["episode_spec"]` is the episode's JSON; `reset(options={"episode": spec})` rebuilds that episode bit for
bit. `info["success"]` (also `info["is_success"]`) is the success predicate; the episode terminates on success
and is truncated at its step limit. Once an episode ended (terminated or truncated), `step()` raises
`ResetNeeded` (a RuntimeError) until `reset()`: the episode is not simulated on (gymnasium's vector envs reset
an ended env instead of stepping it). `get_state()` returns everything an exact continuation needs, laid out as
`state_layout()` says: MuJoCo's full physics state (first, so old full-physics recordings are its prefix), the
user inputs (ctrl, mocap poses, ...), the solver warm start, the env's own bookkeeping and the step count;
`set_state()` of it in an env reset to the same episode continues bit for bit, truncation included. With a MuJoCo
`mjtState` spec, `get_state(spec)`/`set_state(state, spec)` read and write just that MuJoCo state. An env
pickles mid-episode (for process pools and vector envs): the copy is rebuilt from its constructor keywords, the
episode, the physics and solver warm-start state and the seeded generator, so it continues exactly as the
original would; its renderer is created again on the first rendered observation.

## Determinism
A step is a function of (episode, state, action) alone. The controller, the experts and the rest of the step path
do their small linear algebra with MuJoCo's routines or in a fixed order of operations
(`csot_bench.sim.smallmath`), never with BLAS or LAPACK, whose results depend on the thread count and on the CPU
kernel picked at run time. Guaranteed: on the same machine and build (CPU, MuJoCo, NumPy, renderer), the core
suites' trajectories, rendered observations and expert episodes are bit-identical whatever the BLAS / OpenMP
thread count, in every process, and whatever the process simulated or rendered before (measured: 1, 2 and
default OpenBLAS threads, and demos of single-threaded generator workers replay exactly with default threads).
Across machines: not measured (one x86-64 machine with AVX-512 was available); there, forcing OpenBLAS's
Nehalem and SkylakeX kernels changes no bit of the core suites, but MuJoCo's compiled code, libm and the
rasteriser may still round differently on another CPU or build. The external suites run third-party code
(Meta-World, Gymnasium-Robotics) that calls BLAS on small vectors (`np.linalg.norm`): measured bit-identical for
1, 2 and default threads and both kernels here, but not guaranteed by this package.
"""

from __future__ import annotations

import numbers
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from csot_bench import labels
from csot_bench.envs import spaces as obs_spaces
from csot_bench.factors import pools
from csot_bench.sim.renderer import Renderer

OBS_MODES = ("rgb", "rgbd", "state")
"""Observation modes of every CSOT env."""
RENDER_MODES = (None, "rgb_array")


class ResetNeeded(RuntimeError):
    """`step()` was called after the episode ended (terminated or truncated) and before `reset()`."""


def check_choice(name: str, value, valid) -> None:
    """Raise ValueError unless `value` is one of `valid` (the message lists them); a bool or float never stands in
    for an int (`True` is not level 1, `2.0` is not level 2)."""
    if not any(_kind(v) is _kind(value) and v == value for v in valid):
        raise ValueError(f"unknown {name} {value!r}; valid values: {list(valid)}")


def _kind(x) -> type:
    if isinstance(x, bool):
        return bool
    if isinstance(x, numbers.Integral):
        return int
    return float if isinstance(x, numbers.Real) else object


def check_count(name: str, value, lo: int = 1, hi: int | None = None) -> None:
    """Raise ValueError naming `name` unless `value` is an int (not a bool) in [lo, hi]."""
    if (
        not isinstance(value, numbers.Integral)
        or isinstance(value, bool)
        or value < lo
        or (hi is not None and value > hi)
    ):
        raise ValueError(f"{name} must be an int in [{lo}, {'inf' if hi is None else hi}], got {value!r}")


class CSOTEnv(gym.Env):
    """Base of the CSOT-Bench envs; see the module docstring for the shared contract.

    Subclasses build their simulation and episodes and implement `_physics`, `_camera_id` and
    `_geom_labels` (and `_camera_fovy` for rgbd); the base validates the common keywords, builds the
    spaces, checks actions and reset options, renders the camera observations, and handles state,
    pickling and closing.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}
    CAMERAS: tuple[str, ...] = labels.CAMERAS
    """Camera names the env can render."""
    PROPRIO_DIM: int = labels.PROPRIO_DIM
    """Length of the `proprio` observation."""
    STATE_DIM: int = obs_spaces.STATE_DIM
    """Length of the `obs_mode="state"` vector."""
    action_dim: int = labels.ACTION_DIM
    """Size of the action vector (`Box(-1, 1, (action_dim,), float32)`)."""
    _ended: bool = False
    """The last step terminated or truncated the episode; `step()` raises `ResetNeeded` until `reset()`."""

    def __init__(
        self,
        *,
        split: str,
        level: int,
        image_size: int,
        cameras: tuple[str, ...] | list[str],
        obs_mode: str,
        render_mode: str | None,
        **own: Any,
    ):
        """Validate and store the common keywords; `own` are the subclass's other keywords, kept for pickling."""
        check_choice("split", split, pools.SPLITS)
        check_choice("level", level, pools.LEVELS)
        check_choice("obs_mode", obs_mode, OBS_MODES)
        check_choice("render_mode", render_mode, RENDER_MODES)
        check_count("image_size", image_size, 16, 1024)
        if not isinstance(cameras, (tuple, list)):
            raise ValueError(f"cameras must be a list or tuple of names from {list(self.CAMERAS)}, got {cameras!r}")
        cameras = tuple(cameras)
        for cam in cameras:
            check_choice("camera", cam, self.CAMERAS)
        if obs_mode != "state" and (not cameras or len(set(cameras)) != len(cameras)):
            raise ValueError(f"cameras must be distinct names from {list(self.CAMERAS)}, got {list(cameras)}")
        self._kwargs = dict(
            split=split,
            level=level,
            image_size=image_size,
            cameras=list(cameras),
            obs_mode=obs_mode,
            render_mode=render_mode,
            **own,
        )
        self.split, self.level = split, level
        self.image_size, self.cameras, self.obs_mode, self.render_mode = image_size, cameras, obs_mode, render_mode
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.action_dim,), np.float32)
        self.observation_space = obs_spaces.observation_space(
            obs_mode, cameras, image_size, self.PROPRIO_DIM, self.STATE_DIM
        )
        self._renderer: Renderer | None = None
        self.episode: Any = None
        self._t = 0

    # --- subclass hooks -------------------------------------------------------------------------------------
    def _physics(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """The model and data of the current episode."""
        raise NotImplementedError

    def _camera_id(self, cam: str) -> int:
        raise NotImplementedError

    def _geom_labels(self) -> np.ndarray:
        """geom id -> mask label of the current model."""
        raise NotImplementedError

    def _camera_fovy(self, cam: str, cam_id: int) -> float:
        """Vertical field of view (degrees) of a camera, for its intrinsics."""
        raise NotImplementedError

    def _physics_changed(self) -> None:
        """Called after `set_state` wrote the physics state (drop cached derived quantities)."""

    def _snapshot_extra(self) -> dict[str, Any]:
        """What a pickle must carry beyond the episode, step count and physics state."""
        return {}

    def _restore_extra(self, snapshot: dict[str, Any]) -> None:
        """Restore `_snapshot_extra`'s entries of `snapshot` (after the physics state)."""

    # --- checks -----------------------------------------------------------------------------------------------
    @staticmethod
    def _check_reset_options(options: dict[str, Any] | None) -> dict[str, Any]:
        options = options or {}
        unknown = set(options) - {"episode"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; valid: ['episode']")
        return options

    def _check_action(self, action, note: str = "") -> np.ndarray:
        """`action` as float64 after checking its shape and finiteness (not yet clipped); `note` extends the
        shape error."""
        if self.episode is None:
            raise RuntimeError("call reset() before step()")
        if self._ended:
            raise ResetNeeded(
                "step() called after the episode ended (terminated or truncated): call reset() to start a new one"
            )
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (self.action_dim,):
            raise ValueError(f"action must have shape ({self.action_dim},){note}, got {action.shape}")
        if not np.isfinite(action).all():
            raise ValueError(
                f"action has non-finite entries at indices {np.flatnonzero(~np.isfinite(action)).tolist()}"
            )
        return action

    # --- rendering --------------------------------------------------------------------------------------------
    def _ensure_renderer(self) -> Renderer:
        """The env's renderer (created on first use), bound to the current model."""
        if self._renderer is None:
            self._renderer = Renderer(self.image_size, self.image_size)
        self._renderer.bind(self._physics()[0])
        return self._renderer

    def _camera_observations(self) -> dict[str, Any]:
        """`<cam>_rgb` and `<cam>_mask` of every camera, plus depth and camera parameters in rgbd mode."""
        renderer = self._ensure_renderer()
        data, geom_labels = self._physics()[1], self._geom_labels()
        obs: dict[str, Any] = {}
        depth = self.obs_mode == "rgbd"
        for cam in self.cameras:
            cam_id = self._camera_id(cam)
            rgb, mask, depth_m = renderer.render(data, cam_id, geom_labels, depth=depth)
            obs[f"{cam}_rgb"], obs[f"{cam}_mask"] = rgb, mask
            if depth:
                obs[f"{cam}_depth"] = depth_m
                obs[f"{cam}_intrinsics"] = renderer.intrinsics(self._camera_fovy(cam, cam_id))
                obs[f"{cam}_extrinsics"] = renderer.extrinsics(data, cam_id)
        return obs

    def render(self):
        if self.render_mode != "rgb_array" or self.episode is None:
            return None
        rgb, _, _ = self._ensure_renderer().render(self._physics()[1], self._camera_id("agentview"))
        return rgb

    # --- state, pickling, closing -----------------------------------------------------------------------------
    _STATE_PARTS = (
        ("physics", mujoco.mjtState.mjSTATE_FULLPHYSICS),
        ("user", mujoco.mjtState.mjSTATE_USER),
        ("warmstart", mujoco.mjtState.mjSTATE_WARMSTART),
    )

    def state_layout(self) -> dict[str, slice]:
        """Where each part of the `get_state()` vector lies, in order, for the current episode:

        - `physics`: MuJoCo's mjSTATE_FULLPHYSICS (time, qpos, qvel, act, plugin state), always first, so
          `state[layout["physics"]]` is what `get_state(mujoco.mjtState.mjSTATE_FULLPHYSICS)` returns;
        - `user`: mjSTATE_USER (ctrl, applied forces, equality activations, mocap poses, userdata);
        - `warmstart`: mjSTATE_WARMSTART, the constraint solver's warm start (nv values);
        - `extra`: the env's own bookkeeping beyond MuJoCo (empty for the core suites);
        - `step`: the step count of the episode (one value), which decides truncation.
        """
        m = self._physics()[0]
        sizes = [(name, mujoco.mj_stateSize(m, spec)) for name, spec in self._STATE_PARTS]
        sizes += [("extra", len(self._extra_state())), ("step", 1)]
        layout, at = {}, 0
        for name, size in sizes:
            layout[name] = slice(at, at + size)
            at += size
        return layout

    def _extra_state(self) -> np.ndarray:
        """Float64 bookkeeping beyond the MuJoCo state that exact continuation needs (fixed size per episode)."""
        return np.zeros(0)

    def _set_extra_state(self, extra: np.ndarray) -> None:
        """Restore `_extra_state` (called after the MuJoCo state and derived quantities are set)."""

    def get_state(self, spec: int | None = None) -> np.ndarray:
        """The state of the current episode as a float64 vector.

        With no `spec`: everything an exact continuation needs, laid out as `state_layout()` says (MuJoCo's full
        physics and user inputs, the solver warm start, the env's own bookkeeping and the step count);
        `set_state` of it in an env reset to the same episode makes the following steps bit for bit those the
        original would take, truncation included. With a MuJoCo `mjtState` spec: just that MuJoCo state.
        """
        m, d = self._physics()
        if spec is not None:
            state = np.empty(mujoco.mj_stateSize(m, spec))
            mujoco.mj_getState(m, d, state, spec)
            return state
        parts = [self.get_state(part) for _, part in self._STATE_PARTS]
        parts += [np.asarray(self._extra_state(), dtype=np.float64), np.array([float(self._t)])]
        return np.concatenate(parts)

    def set_state(self, state: np.ndarray, spec: int | None = None) -> None:
        """Set a state of `get_state` (same episode, same `spec`) and recompute derived quantities.

        Without `spec` this also restores the warm start, the env's bookkeeping and the step count."""
        m, d = self._physics()
        layout = self.state_layout() if spec is None else None
        size = layout["step"].stop if spec is None else mujoco.mj_stateSize(m, spec)
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (size,):
            raise ValueError(f"state must have shape ({size},) for this episode, got {state.shape}")
        if spec is not None:
            mujoco.mj_setState(m, d, state, spec)
            mujoco.mj_forward(m, d)
            self._physics_changed()
            return
        for name, part in self._STATE_PARTS[:2]:
            mujoco.mj_setState(m, d, state[layout[name]], part)
        mujoco.mj_forward(m, d)
        # mj_forward replaced the solver's warm start with its own result: put the saved one back
        mujoco.mj_setState(m, d, state[layout["warmstart"]], mujoco.mjtState.mjSTATE_WARMSTART)
        self._set_extra_state(state[layout["extra"]])
        self._t = int(state[layout["step"]][0])
        self._physics_changed()

    def __getstate__(self):
        snapshot = None
        if self.episode is not None:
            snapshot = {
                "episode": self.episode.to_dict(),
                "t": self._t,
                "ended": self._ended,
                **self._snapshot_extra(),
                "integration": self.get_state(mujoco.mjtState.mjSTATE_INTEGRATION),
                "warmstart": self.get_state(mujoco.mjtState.mjSTATE_WARMSTART),
            }
        rng = self._np_random.bit_generator.state if self._np_random is not None else None
        return {"kwargs": self._kwargs, "snapshot": snapshot, "rng": rng}

    def __setstate__(self, state):
        self.__init__(**state["kwargs"])
        if state["rng"] is not None:
            self._np_random = np.random.Generator(np.random.PCG64())
            self._np_random.bit_generator.state = state["rng"]
        snap = state["snapshot"]
        if snap is not None:
            rng = self._np_random
            self.reset(options={"episode": snap["episode"]})
            self._np_random = rng
            self.set_state(snap["integration"], mujoco.mjtState.mjSTATE_INTEGRATION)
            # mj_forward in set_state overwrote the solver's warm start: put the saved one back
            m, d = self._physics()
            mujoco.mj_setState(m, d, snap["warmstart"], mujoco.mjtState.mjSTATE_WARMSTART)
            self._restore_extra(snap)
            self._t, self._ended = snap["t"], snap["ended"]

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
