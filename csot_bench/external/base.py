"""ExternalSceneEnv: what the Meta-World and Fetch scene suites share (reset from a seed or a spec, the scene
factors and distractors, the step and observation layout). Subclasses wrap one native env per task
(`NativeTask`). The keywords, rendering, state and pickling that every CSOT env shares come from
`csot_bench.envs.base.CSOTEnv`.

Randomness: one source, `self.np_random`, seeded by `reset(seed=...)`. It draws the task (when the env has
several), the native seed that seeds the simulator's own reset generator, and the scene factors. The simulator
never touches the global `np.random` on this path, so a global `np.random.seed` call changes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from csot_bench.envs.base import CSOTEnv, check_choice
from csot_bench.external.episode import ExternalEpisode
from csot_bench.external.scene_factors import SceneHandles, max_distractors, place_distractors, sample_factors
from csot_bench.factors import pools

CAMERAS = ("agentview", "wrist")


def require(module: str):
    """Import an optional dependency of the external suites, or say how to install it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"{module} is needed by the external suites: pip install 'csot-bench[external]' ({exc})"
        ) from exc


@dataclass
class NativeTask:
    """One native env of a task, built with the CSOT scene elements, and what rendering needs about it."""

    task: str
    env: Any
    model: mujoco.MjModel
    data: mujoco.MjData
    handles: SceneHandles
    geom_labels: np.ndarray


class ExternalSceneEnv(CSOTEnv):
    """Base of the external scene suites; see the subclasses' docstrings for spaces, factors and success."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}
    CAMERAS = CAMERAS
    SUITE: str = ""
    TASKS: tuple[str, ...] = ()
    DEFAULT_TASKS: tuple[str, ...] = ()
    PROPRIO_DIM: int = 0
    STATE_DIM: int = 0
    action_dim: int = 4
    """Native action size (both suites: 3-D end-effector displacement + gripper); csot-eval checks agents against it."""

    def __init__(
        self,
        split: str = "train",
        task: str | None = None,
        level: int = 2,
        image_size: int = 128,
        cameras: tuple[str, ...] | list[str] = CAMERAS,
        obs_mode: str = "rgb",
        render_mode: str | None = None,
    ):
        super().__init__(
            split=split,
            level=level,
            image_size=image_size,
            cameras=cameras,
            obs_mode=obs_mode,
            render_mode=render_mode,
            task=task,
        )
        if task is not None:
            check_choice(f"{self.SUITE} task", task, self.TASKS)
        self.task = task
        self.tasks = (task,) if task is not None else self.DEFAULT_TASKS
        self.n_slots = (
            max(max_distractors("test", lv) for lv in pools.LEVELS) if split == "test" else max_distractors("train", 0)
        )
        self._natives: dict[str, NativeTask] = {}
        self.native: NativeTask | None = None
        self.episode: ExternalEpisode | None = None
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
    def _native_for(self, task: str) -> NativeTask:
        if task not in self._natives:
            self._natives[task] = self._build_native(task)
        return self._natives[task]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = self._check_reset_options(options)
        if "episode" in options:
            episode = ExternalEpisode.from_dict(options["episode"])
            if episode.suite != self.SUITE:
                raise ValueError(f"episode of suite {episode.suite!r} given to a {self.SUITE!r} env")
            check_choice(f"{self.SUITE} task", episode.task, self.TASKS)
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
            episode = ExternalEpisode(
                suite=self.SUITE,
                split=self.split,
                level=self.level if self.split == "test" else 0,
                task=task,
                instruction=self.instruction(task),
                native_seed=native_seed,
                scene=factors,
                seed=int(seed) if seed is not None else -1,
                max_steps=self.max_steps(task),
            )
        native.handles.apply(episode.scene, native.data)
        mujoco.mj_forward(native.model, native.data)
        self.native, self.episode, self._t, self._ended = native, episode, 0, False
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
        action = self._check_action(action, f" (native {self.SUITE} action space)")
        success = bool(self._native_step(self.native, np.clip(action, -1.0, 1.0).astype(np.float32)))
        self._t += 1
        truncated = self._t >= self.episode.max_steps and not success
        self._ended = success or truncated
        return self._observation(), float(success), success, truncated, self._info(success)

    # --- observations ----------------------------------------------------------------------------------------
    def _physics(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        return self.native.model, self.native.data

    def _camera_id(self, cam: str) -> int:
        h = self.native.handles
        return h.agentview if cam == "agentview" else h.wrist

    def _geom_labels(self) -> np.ndarray:
        return self.native.geom_labels

    def _camera_fovy(self, cam: str, cam_id: int) -> float:
        return float(self.native.model.cam_fovy[cam_id])

    def _observation(self):
        native = self.native
        if self.obs_mode == "state":
            return self._state(native).astype(np.float32)
        obs = self._camera_observations()
        obs["proprio"] = self._proprio(native).astype(np.float32)
        obs["instruction"] = self.episode.instruction
        return obs

    def _info(self, success: bool) -> dict[str, Any]:
        e = self.episode
        return {
            "success": bool(success),
            "is_success": bool(success),
            "task": e.task,
            "instruction": e.instruction,
            "step": self._t,
            "episode_spec": self._episode_json,
            "factors": dict(self._factors),
        }

    # --- pickling, closing ------------------------------------------------------------------------------------
    def _native_snapshot(self) -> dict:
        """Native bookkeeping beyond the physics state that a pickle must carry (subclasses extend)."""
        return {"native_obs": self._native_obs}

    def _native_restore(self, snap: dict) -> None:
        self._native_obs = snap["native_obs"]

    def _snapshot_extra(self) -> dict[str, Any]:
        return {"native": self._native_snapshot()}

    def _restore_extra(self, snapshot: dict[str, Any]) -> None:
        self._native_restore(snapshot["native"])

    def close(self):
        super().close()
        for native in self._natives.values():
            native.env.close()
        self._natives.clear()
