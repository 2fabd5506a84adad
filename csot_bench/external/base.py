"""ExternalSceneEnv: what the Meta-World and Fetch scene suites share (kwargs, reset from a seed or a spec, the
observation contract, rendering, state, pickling). Subclasses wrap one native env per task (`NativeTask`).

Randomness: one source, `self.np_random`, seeded by `reset(seed=...)`. It draws the task (when the env has
several), the native seed that seeds the simulator's own reset generator, and the scene factors. The simulator
never touches the global `np.random` on this path, so a global `np.random.seed` call changes nothing.
"""

from __future__ import annotations

import string
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from csot_bench import labels
from csot_bench.external.episode import ExternalEpisode
from csot_bench.external.scene_factors import SceneHandles, max_distractors, place_distractors, sample_factors
from csot_bench.factors import pools
from csot_bench.sim.renderer import Renderer

OBS_MODES = ("rgb", "rgbd", "state")
CAMERAS = ("agentview", "wrist")
INSTRUCTION_CHARSET = string.ascii_lowercase + string.digits + " -,.'"


def require(module: str):
    """Import an optional dependency of the external suites, or say how to install it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"{module} is needed by the external suites: pip install 'csot-bench[external]' ({exc})") from exc


def _choice(name: str, value, valid) -> None:
    if value not in valid:
        raise ValueError(f"unknown {name} {value!r}; valid values: {list(valid)}")


@dataclass
class NativeTask:
    """One native env of a task, built with the CSOT scene elements, and what rendering needs about it."""

    task: str
    env: Any
    model: mujoco.MjModel
    data: mujoco.MjData
    handles: SceneHandles
    geom_labels: np.ndarray


class ExternalSceneEnv(gym.Env):
    """Base of the external scene suites; see the subclasses' docstrings for spaces, factors and success."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}
    SUITE: str = ""
    TASKS: tuple[str, ...] = ()
    DEFAULT_TASKS: tuple[str, ...] = ()
    PROPRIO_DIM: int = 0
    STATE_DIM: int = 0
    action_dim: int = 4
    """Native action size (both suites: 3-D end-effector displacement + gripper); csot-eval checks agents against it."""

    def __init__(self, split: str = "train", task: str | None = None, level: int = 2, image_size: int = 128,
                 cameras: tuple[str, ...] | list[str] = CAMERAS, obs_mode: str = "rgb", render_mode: str | None = None):
        _choice("split", split, pools.SPLITS)
        _choice("level", level, pools.LEVELS)
        _choice("obs_mode", obs_mode, OBS_MODES)
        _choice("render_mode", render_mode, (None, "rgb_array"))
        if not isinstance(image_size, int) or not 16 <= image_size <= 1024:
            raise ValueError(f"image_size must be an int in [16, 1024], got {image_size!r}")
        cameras = tuple(cameras)
        for cam in cameras:
            _choice("camera", cam, CAMERAS)
        if obs_mode != "state" and (not cameras or len(set(cameras)) != len(cameras)):
            raise ValueError(f"cameras must be distinct names from {list(CAMERAS)}, got {list(cameras)}")
        if task is not None:
            _choice(f"{self.SUITE} task", task, self.TASKS)
        self._kwargs = dict(split=split, task=task, level=level, image_size=image_size, cameras=list(cameras),
                            obs_mode=obs_mode, render_mode=render_mode)
        self.split, self.task, self.level = split, task, level
        self.image_size, self.cameras, self.obs_mode, self.render_mode = image_size, cameras, obs_mode, render_mode
        self.tasks = (task,) if task is not None else self.DEFAULT_TASKS
        self.n_slots = max(max_distractors("test", lv) for lv in pools.LEVELS) if split == "test" else max_distractors("train", 0)
        self.action_space = spaces.Box(-1.0, 1.0, (self.action_dim,), np.float32)
        self.observation_space = self._observation_space()
        self._natives: dict[str, NativeTask] = {}
        self._renderer: Renderer | None = None
        self.native: NativeTask | None = None
        self.episode: ExternalEpisode | None = None
        self._t = 0
        self._native_for(self.tasks[0])  # build now: a bad install fails at make(), not at the first reset

    # --- subclass hooks -------------------------------------------------------------------------------------
    def _build_native(self, task: str) -> NativeTask:
        raise NotImplementedError

    def _native_reset(self, native: NativeTask, native_seed: int) -> None:
        raise NotImplementedError

    def _native_step(self, native: NativeTask, action: np.ndarray) -> bool:
        """Step the native env; return its success predicate."""
        raise NotImplementedError

    def _keep_out(self, native: NativeTask) -> np.ndarray:
        """(K, 2) xy points that distractors keep clear of (task objects, goal, hand)."""
        raise NotImplementedError

    def _goal(self, native: NativeTask) -> np.ndarray | None:
        return None

    def _proprio(self, native: NativeTask) -> np.ndarray:
        raise NotImplementedError

    def native_state(self) -> np.ndarray:
        """The native state vector of the current step (what `obs_mode="state"` returns; experts read it)."""
        return self._state(self.native)

    def _state(self, native: NativeTask) -> np.ndarray:
        raise NotImplementedError

    def instruction(self, task: str) -> str:
        raise NotImplementedError

    def max_steps(self, task: str) -> int:
        raise NotImplementedError

    # --- building and resetting -----------------------------------------------------------------------------
    def _observation_space(self) -> spaces.Space:
        if self.obs_mode == "state":
            return spaces.Box(-np.inf, np.inf, (self.STATE_DIM,), np.float32)
        s, entries = self.image_size, {}
        for cam in self.cameras:
            entries[f"{cam}_rgb"] = spaces.Box(0, 255, (s, s, 3), np.uint8)
            entries[f"{cam}_mask"] = spaces.Box(0, max(labels.MASK_LABELS), (s, s), np.uint8)
            if self.obs_mode == "rgbd":
                entries[f"{cam}_depth"] = spaces.Box(0.0, np.inf, (s, s), np.float32)
                entries[f"{cam}_intrinsics"] = spaces.Box(-np.inf, np.inf, (3, 3), np.float32)
                entries[f"{cam}_extrinsics"] = spaces.Box(-np.inf, np.inf, (4, 4), np.float32)
        entries["proprio"] = spaces.Box(-np.inf, np.inf, (self.PROPRIO_DIM,), np.float32)
        entries["instruction"] = spaces.Text(max_length=200, min_length=1, charset=INSTRUCTION_CHARSET)
        return spaces.Dict(entries)

    def _native_for(self, task: str) -> NativeTask:
        if task not in self._natives:
            self._natives[task] = self._build_native(task)
        return self._natives[task]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"episode"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; valid: ['episode']")
        if "episode" in options:
            episode = ExternalEpisode.from_dict(options["episode"])
            if episode.suite != self.SUITE:
                raise ValueError(f"episode of suite {episode.suite!r} given to a {self.SUITE!r} env")
            _choice(f"{self.SUITE} task", episode.task, self.TASKS)
            if episode.split != self.split:  # the distractor slots are built from the split's pool
                raise ValueError(f"a {episode.split!r} episode needs an env made with split={episode.split!r}")
            native = self._native_for(episode.task)
            self._reset_native(native, episode.native_seed)
        else:
            rng = self.np_random
            task = self.tasks[int(rng.integers(len(self.tasks)))]
            native_seed = int(rng.integers(2**31 - 1))
            factors, chosen = sample_factors(rng, self.split, self.level)
            native = self._native_for(task)
            self._reset_native(native, native_seed)
            placed = place_distractors(rng, chosen, native.handles.layout.distractor_region, self._keep_out(native))
            factors = type(factors)(**{**factors.__dict__, "distractors": placed})
            episode = ExternalEpisode(suite=self.SUITE, split=self.split, level=self.level if self.split == "test" else 0,
                                      task=task, instruction=self.instruction(task), native_seed=native_seed,
                                      scene=factors, seed=int(seed) if seed is not None else -1,
                                      max_steps=self.max_steps(task))
        native.handles.apply(episode.scene, native.data)
        mujoco.mj_forward(native.model, native.data)
        self.native, self.episode, self._t = native, episode, 0
        self._episode_json, self._factors = episode.to_json(), episode.factors()
        return self._observation(), self._info(False)

    def _reset_native(self, native: NativeTask, native_seed: int) -> None:
        """Native reset with every distractor parked, then the goal marker at the native goal."""
        native.handles.park_distractors(native.data)
        self._native_reset(native, native_seed)
        goal = self._goal(native)
        native.handles.set_goal(goal if goal is not None else (0.0, 0.0, -5.0))
        mujoco.mj_forward(native.model, native.data)

    # --- stepping ------------------------------------------------------------------------------------------
    def step(self, action):
        if self.episode is None:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (self.action_dim,):
            raise ValueError(f"action must have shape ({self.action_dim},) (native {self.SUITE} action space), got {action.shape}")
        if not np.isfinite(action).all():
            raise ValueError(f"action has non-finite entries at indices {np.flatnonzero(~np.isfinite(action)).tolist()}")
        success = bool(self._native_step(self.native, np.clip(action, -1.0, 1.0).astype(np.float32)))
        self._t += 1
        truncated = self._t >= self.episode.max_steps and not success
        return self._observation(), float(success), success, truncated, self._info(success)

    # --- observations ----------------------------------------------------------------------------------------
    def _ensure_renderer(self) -> Renderer:
        if self._renderer is None:
            self._renderer = Renderer(self.image_size, self.image_size)
        self._renderer.bind(self.native.model)
        return self._renderer

    def _camera_id(self, cam: str) -> int:
        h = self.native.handles
        return h.agentview if cam == "agentview" else h.wrist

    def _observation(self):
        native = self.native
        if self.obs_mode == "state":
            return self._state(native).astype(np.float32)
        renderer = self._ensure_renderer()
        obs: dict[str, Any] = {}
        depth = self.obs_mode == "rgbd"
        for cam in self.cameras:
            cam_id = self._camera_id(cam)
            rgb, mask, depth_m = renderer.render(native.data, cam_id, native.geom_labels, depth=depth)
            obs[f"{cam}_rgb"], obs[f"{cam}_mask"] = rgb, mask
            if depth:
                obs[f"{cam}_depth"] = depth_m
                obs[f"{cam}_intrinsics"] = renderer.intrinsics(float(native.model.cam_fovy[cam_id]))
                obs[f"{cam}_extrinsics"] = renderer.extrinsics(native.data, cam_id)
        obs["proprio"] = self._proprio(native).astype(np.float32)
        obs["instruction"] = self.episode.instruction
        return obs

    def _info(self, success: bool) -> dict[str, Any]:
        e = self.episode
        return {"success": bool(success), "is_success": bool(success), "task": e.task, "instruction": e.instruction,
                "step": self._t, "episode_spec": self._episode_json, "factors": dict(self._factors)}

    def render(self):
        if self.render_mode != "rgb_array" or self.episode is None:
            return None
        rgb, _, _ = self._ensure_renderer().render(self.native.data, self.native.handles.agentview)
        return rgb

    # --- state, pickling, closing ---------------------------------------------------------------------------
    def get_state(self, spec: int = mujoco.mjtState.mjSTATE_FULLPHYSICS) -> np.ndarray:
        m, d = self.native.model, self.native.data
        state = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, state, spec)
        return state

    def set_state(self, state: np.ndarray, spec: int = mujoco.mjtState.mjSTATE_FULLPHYSICS) -> None:
        m, d = self.native.model, self.native.data
        size = mujoco.mj_stateSize(m, spec)
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (size,):
            raise ValueError(f"state must have shape ({size},) for this episode, got {state.shape}")
        mujoco.mj_setState(m, d, state, spec)
        mujoco.mj_forward(m, d)

    def _native_snapshot(self) -> dict:
        """Native bookkeeping beyond the physics state that a pickle must carry (subclasses extend)."""
        return {"native_obs": self._native_obs}

    def _native_restore(self, snap: dict) -> None:
        self._native_obs = snap["native_obs"]

    def __getstate__(self):
        snapshot = None
        if self.episode is not None:
            snapshot = {"episode": self.episode.to_dict(), "t": self._t, "native": self._native_snapshot(),
                        "integration": self.get_state(mujoco.mjtState.mjSTATE_INTEGRATION),
                        "warmstart": self.get_state(mujoco.mjtState.mjSTATE_WARMSTART)}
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
            m, d = self.native.model, self.native.data
            mujoco.mj_setState(m, d, snap["warmstart"], mujoco.mjtState.mjSTATE_WARMSTART)  # mj_forward overwrote it
            self._native_restore(snap["native"])
            self._t = snap["t"]

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        for native in self._natives.values():
            native.env.close()
        self._natives.clear()
