"""SuiteEnv: one CSOT-Bench suite (Scene, Object, Task or Compound axis) as a gymnasium environment.

The constructor keywords, rendering, state and pickling that every CSOT env shares are described in
`csot_bench.envs.base`; this module adds the suite's own spaces, episodes and success conditions.

## Action space
`Box(-1, 1, (7,), float32)`, applied at 20 Hz (25 physics steps of 2 ms):

| index | meaning                                   | range   | unit after scaling          |
|-------|-------------------------------------------|---------|-----------------------------|
| 0-2   | end-effector translation (x, y, z), world | [-1, 1] | x 0.03 m per step           |
| 3-5   | end-effector rotation (axis-angle), world | [-1, 1] | x 0.25 rad per step         |
| 6     | gripper                                   | [-1, 1] | -1 fully open, +1 closed    |

Values outside [-1, 1] are clipped; NaN, inf or a wrong shape raise ValueError.

## Observation space (`obs_mode="rgb"`, the default; `"rgbd"` adds depth and camera parameters)
| key                  | shape, dtype          | content                                                           |
|----------------------|-----------------------|-------------------------------------------------------------------|
| `<cam>_rgb`          | (S, S, 3) uint8       | upright colour image, for each camera in `cameras`                |
| `<cam>_mask`         | (S, S) uint8          | labels 0 background, 1 arm, 2 hand, 3 target, 4 reference, 5 distractor (training supervision) |
| `<cam>_depth`        | (S, S) float32        | metres along the optical axis (rgbd)                              |
| `<cam>_intrinsics`   | (3, 3) float32        | pinhole K in pixels, OpenCV convention (rgbd)                     |
| `<cam>_extrinsics`   | (4, 4) float32        | world_from_camera, OpenCV axes: x right, y down, z forward (rgbd) |
| `proprio`            | (15,) float32         | 0-2 ee position (m), 3-6 ee quaternion (w, x, y, z), 7 gripper width (m, 0-0.08), 8-14 joint angles (rad) |
| `instruction`        | str                   | the task in words                                                 |

`obs_mode="state"` (privileged, for state-based baselines) returns a flat `(STATE_DIM,)` float32 vector instead:
proprio (15), target position and quaternion (7), reference pose (7, zeros if none), task one-hot (7), relation
one-hot (7). Cameras: `agentview` (third person, pose randomised on the Scene axis), `wrist` (on the hand),
`sideview` (fixed). The table frame has z = 0 on the table top; the robot base is at x = -0.56 facing +x.

## Randomizations (pools and bands in `csot_bench.factors.pools`; train and test values are disjoint)
- Scene: table, floor and wall textures; key-light azimuth, elevation, intensity and tint; third-person camera
  azimuth, elevation and distance; distractor shapes and count.
- Object: category (8 train, 4 held-out), size scale, colour, material, placement region of the target.
- Task: skill x object and skill x relation combinations, and the relation "behind", held out at levels 1-3.
`split="train"` draws the fine-tuning distribution (the same for every suite); `split="test"` shifts the suite's own
axis (all three for Compound) at severity `level` 1-3. Every episode is an `EpisodeSpec`, whose JSON is
`info["episode_spec"]` (a string, so infos share no mutable objects); `reset(options={"episode": spec})` with the
spec, its dict or its JSON rebuilds the episode bit for bit; every field of such a spec is checked first against
its pool and range (`csot_bench.spec.validate`, and the task's relations and reference), and a bad one raises
ValueError naming the field path, the value and what is allowed. `info["factors"]` holds the flat factor values.

## Success conditions (checked every step; the episode terminates on success)
- every task: each object the instruction does not ask to move (reference, receptacle, stack base, distractors;
  for reach the target too) is within 2 cm and 15 degrees of its rest pose (`csot_bench.tasks.base.EpisodeLog`).
- reach: the hand or a finger touches the target, the hand is still (< 5 cm/s), the target stands on the table.
- lift: the target is pinched between the fingers, touches nothing but the gripper, its lowest point is 8 cm
  above the table, moving < 5 cm/s.
- place-on / place-in: the target rests on / inside the receptacle alone (contact, within its footprint, below the
  rim for place-in), not touching the table or the gripper, settled (< 3 cm/s, < 0.5 rad/s), upright where it has
  one.
- place-beside / push: the target rests on the table within 30 degrees of the relation's axis from the reference
  and at most r_target + r_reference + 6 cm from it, released (push: not grasped), settled, upright where it has
  one; a push never lifts the target above 2 cm nor has it airborne for more than 3 steps.
- stack: the target rests on top of the reference alone; the reference stands on the table where it stood; both
  upright; released and settled.
Episodes are truncated at the task's step limit; a physics instability ends the episode with
`info["physics_unstable"] = True` and the last valid observation. An object that leaves the table (its centre
drops below the table top) ends the episode as a failure: truncated (not terminated, so `terminated` still means
success) with `info["object_off_table"] = True` (False in every other info); the floor catches it, so it rests
there instead of falling.
"""

from __future__ import annotations

import collections
from typing import Any

import mujoco
import numpy as np

from csot_bench import labels
from csot_bench.envs import spaces as obs_spaces
from csot_bench.envs.base import CSOTEnv, check_choice, check_count
from csot_bench.episodes.sampler import sample_episode
from csot_bench.factors import pools
from csot_bench.sim.controller import EEDeltaController
from csot_bench.sim.scene import CAMERA_FOVY, SUBSTEPS, SceneModel
from csot_bench.sim.state import SimView
from csot_bench.spec import EpisodeSpec, check_task
from csot_bench.suites import get_suite, suite_names
from csot_bench.tasks import TASKS
from csot_bench.tasks.base import EpisodeLog

WRIST_FOVY = 75.0
OFF_TABLE_Z = -0.05
"""Height (m, table frame) below which an object's centre has left the table top: it fell over the edge."""


class SuiteEnv(CSOTEnv):
    """A CSOT-Bench suite; see the module docstring for spaces, randomizations and success conditions, and
    `csot_bench.envs.base` for the keywords, state and pickling every CSOT env shares."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}
    CAMERAS = labels.CAMERAS

    def __init__(
        self,
        suite: str = "scene",
        split: str = "train",
        task: str | None = None,
        level: int = 2,
        image_size: int = 128,
        cameras: tuple[str, ...] | list[str] = labels.DEFAULT_CAMERAS,
        obs_mode: str = "rgb",
        render_mode: str | None = None,
        model_cache: int = 4,
    ):
        check_choice("suite", suite, suite_names(external=False))
        check_count("model_cache", model_cache)
        super().__init__(
            split=split,
            level=level,
            image_size=image_size,
            cameras=cameras,
            obs_mode=obs_mode,
            render_mode=render_mode,
            suite=suite,
            task=task,
            model_cache=model_cache,
        )
        self.tasks = get_suite(suite).tasks(split, level)
        if task is not None:
            check_choice(f"task for {suite}/{split}/level {level}", task, self.tasks)
        self.suite, self.task = suite, task
        self._models: collections.OrderedDict[tuple, tuple[SceneModel, mujoco.MjData]] = collections.OrderedDict()
        self._model_cache = model_cache
        self.episode: EpisodeSpec | None = None
        self.scene: SceneModel | None = None
        self.data: mujoco.MjData | None = None
        self.view: SimView | None = None
        self.controller: EEDeltaController | None = None

    # --- building and resetting -------------------------------------------------------------------------
    def _scene_for(self, episode: EpisodeSpec) -> tuple[SceneModel, mujoco.MjData]:
        key = episode.build_key()
        if key in self._models:
            self._models.move_to_end(key)
        else:
            scene = SceneModel(episode, self.image_size)
            self._models[key] = (scene, mujoco.MjData(scene.model))
            while len(self._models) > self._model_cache:
                old, _ = self._models.popitem(last=False)[1]
                if self._renderer is not None:
                    self._renderer.release(old.model)
        return self._models[key]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = self._check_reset_options(options)
        if "episode" in options:
            episode = options["episode"]
            episode = episode.validate() if isinstance(episode, EpisodeSpec) else EpisodeSpec.from_dict(episode)
            check_task(episode, TASKS[episode.task])
        else:
            episode_seed = int(self.np_random.integers(2**31 - 1))
            episode = sample_episode(self.np_random, self.suite, self.split, self.level, self.task, episode_seed)
        self.episode = episode
        self.scene, self.data = self._scene_for(episode)
        self.scene.apply(episode, self.data)
        self.view = SimView(self.scene, self.data)
        s = self.scene
        self.controller = EEDeltaController(
            s.model, s.arm_qpos, s.arm_dof, s.grip_site, s.arm_act, s.finger_act, s.home_qpos
        )
        self._t, self._ended = 0, False
        self._task = TASKS[episode.task]
        self._episode_json, self._factors = episode.to_json(), episode_factors(episode)
        self._upright = self._target_upright(episode)
        self._log = self._task.start(self.view, episode)
        return self._observation(), self._info(False, False)

    @staticmethod
    def _target_upright(episode: EpisodeSpec) -> bool:
        category = pools.OBJECT_CATEGORIES.get(episode.objects[0].category)
        return bool(category.upright) if category is not None else True

    # --- stepping ------------------------------------------------------------------------------------------
    def step(self, action):
        action = np.clip(self._check_action(action), -1.0, 1.0)
        before, warnings = self.get_state(mujoco.mjtState.mjSTATE_INTEGRATION), self.view.instability_count()
        self.controller.apply(self.data, action)
        mujoco.mj_step(self.scene.model, self.data, SUBSTEPS)
        # positions and contacts of the new state, not the last substep's
        mujoco.mj_forward(self.scene.model, self.data)
        self.view.invalidate()
        self._t += 1
        if self.view.unstable(warnings):
            self.set_state(before, mujoco.mjtState.mjSTATE_INTEGRATION)
            self._ended = True
            return self._observation(), 0.0, False, True, self._info(False, True)
        self._log.record(self.view)
        success = self._task.success(self.view, self.episode.relation, self._upright, self._log)
        off_table = self._object_off_table()
        truncated = (self._t >= self.episode.max_steps or off_table) and not success
        self._ended = success or truncated
        return self._observation(), float(success), success, truncated, self._info(success, False, off_table)

    def _object_off_table(self) -> bool:
        """Whether an object has left the table (its centre is below the table top: it went over the edge)."""
        return any(self.view.pos(i)[2] < OFF_TABLE_Z for i in range(len(self.episode.objects)))

    def _snapshot_extra(self) -> dict[str, Any]:
        return {"task_log": self._log.to_dict()}

    def _restore_extra(self, snapshot: dict[str, Any]) -> None:
        self._log = EpisodeLog.from_dict(snapshot["task_log"])

    # --- observations --------------------------------------------------------------------------------------
    def _physics(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        return self.scene.model, self.data

    def _camera_id(self, cam: str) -> int:
        return self.scene.cam_ids[cam]

    def _geom_labels(self) -> np.ndarray:
        return self.scene.geom_labels

    def _camera_fovy(self, cam: str, cam_id: int) -> float:
        return WRIST_FOVY if cam == "wrist" else CAMERA_FOVY

    def _physics_changed(self) -> None:
        self.view.invalidate()

    def _observation(self):
        episode, view = self.episode, self.view
        if self.obs_mode == "state":
            return obs_spaces.state_vector(
                view,
                episode.task,
                episode.relation,
                len(episode.objects) > 1 and episode.objects[1].role == "reference",
            )
        obs = self._camera_observations()
        obs["proprio"] = view.proprio()
        obs["instruction"] = episode.instruction
        return obs

    def _info(self, success: bool, unstable: bool, off_table: bool = False) -> dict[str, Any]:
        episode = self.episode
        info = {
            "success": bool(success),
            "is_success": bool(success),
            "task": episode.task,
            "relation": episode.relation,
            "instruction": episode.instruction,
            "step": self._t,
            "episode_spec": self._episode_json,
            "factors": dict(self._factors),
            "object_off_table": bool(off_table),
        }
        if unstable:
            info["physics_unstable"] = True
        return info

    def close(self):
        super().close()
        self._models.clear()


def episode_factors(episode: EpisodeSpec) -> dict[str, Any]:
    """Flat factor values of an episode (for per-factor breakdowns of results)."""
    target = episode.objects[0]
    factors = {f"scene.{k}": v for k, v in episode.scene.__dict__.items()}
    factors.update(
        {
            "object.category": target.category,
            "object.scale": target.scale,
            "object.color": target.color,
            "object.material": target.material,
            "object.x": target.xy[0],
            "object.y": target.xy[1],
            "task.skill": TASKS[episode.task].skill,
            "task.relation": episode.relation,
            "scene.distractors": sum(o.role == "distractor" for o in episode.objects),
        }
    )
    reference = [o for o in episode.objects if o.role == "reference"]
    factors["object.reference"] = reference[0].category if reference else None
    return factors
