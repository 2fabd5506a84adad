"""FetchSceneEnv (`CSOT/Fetch-Scene-v0`): Gymnasium-Robotics Fetch tasks under the CSOT Scene axis.

The native env is the installed `gymnasium_robotics.envs.fetch` class of the task (MuJoCo bindings), built from
its own XML with the CSOT scene elements added through MjSpec (`scene_factors.add_scene_elements`).

## Action space (native)
`Box(-1, 1, (4,), float32)`, at 25 Hz (20 physics steps of 2 ms):

| index | meaning                                   | range   | unit after scaling                          |
|-------|-------------------------------------------|---------|---------------------------------------------|
| 0-2   | gripper (mocap) displacement x, y, z       | [-1, 1] | x 0.05 m per step, world frame              |
| 3     | finger position command                   | [-1, 1] | -1 closed .. +1 open (ignored by push, slide, where the gripper is blocked closed) |

Not the core suites' 7-D action: `env.action_dim == 4`, and csot-eval refuses agents whose action size differs.

## Observation space (`obs_mode="rgb"` default; `"rgbd"` adds depth and camera parameters as in the core suites)
| key             | shape, dtype    | content                                                                      |
|-----------------|-----------------|------------------------------------------------------------------------------|
| `agentview_rgb` | (S, S, 3) uint8 | upright third-person view from across the table, pose from the Scene axis   |
| `wrist_rgb`     | (S, S, 3) uint8 | upright view from the gripper, looking ahead and down past the fingers       |
| `<cam>_mask`    | (S, S) uint8    | 0 background, 1 arm, 2 hand, 3 target, 4 reference, 5 distractor             |
| `proprio`       | (10,) float32   | 0-2 grip site position (m, world); 3-4 finger joint positions (m); 5-7 grip velocity x dt (m); 8-9 finger velocities x dt (m) |
| `instruction`   | str             | the task's template                                                          |

Labels: hand = `robot0:gripper_link` and its fingers; arm = the rest of the Fetch; target = the block or puck
(for `reach`, the goal marker); reference = the goal marker (a red sphere at the native goal, which the native
scene only shows as a site). `obs_mode="state"` returns 28 values: the native `observation` (25 for push, slide
and pick-and-place; reach's 10 followed by zeros) then the native `desired_goal` (3).

## Randomizations
- Native: object and goal positions from Gymnasium-Robotics' own reset, driven by `native_seed` (its `np_random`
  is re-seeded from `self.np_random` every reset).
- Scene (pools and bands of `csot_bench.factors.pools`, train and test disjoint, test graded by `level`): table and
  floor textures, a backdrop wall texture, key light (the native light stays as fill), third-person camera
  azimuth/elevation/distance, distractors of the split's pool on the table clear of the object, goal and path.

## Success conditions
The native predicate (`info["is_success"]`: object, or gripper for reach, within 5 cm of the goal); the episode
terminates on success and is truncated after 50 steps (the native registration's horizon) for reach, and 100 for
push, slide and pick-and-place (room for a scripted expert that moves without overshooting).
"""

from __future__ import annotations

import mujoco
import numpy as np

from csot_bench import labels
from csot_bench.external.base import ExternalSceneEnv, NativeTask, require
from csot_bench.external.scene_factors import PREFIX, SceneHandles, SceneLayout, add_scene_elements

TASK_CLASSES = {
    "reach": ("gymnasium_robotics.envs.fetch.reach", "MujocoFetchReachEnv"),
    "push": ("gymnasium_robotics.envs.fetch.push", "MujocoFetchPushEnv"),
    "slide": ("gymnasium_robotics.envs.fetch.slide", "MujocoFetchSlideEnv"),
    "pick-and-place": ("gymnasium_robotics.envs.fetch.pick_and_place", "MujocoFetchPickAndPlaceEnv"),
}
INSTRUCTIONS = {
    "reach": "move the gripper to the red goal",
    "push": "push the black block to the red goal",
    "slide": "slide the black puck to the red goal",
    "pick-and-place": "pick up the black block and place it at the red goal",
}
MAX_STEPS = {"reach": 50, "push": 100, "slide": 100, "pick-and-place": 100}
HAND_ROOT = "robot0:gripper_link"


def _layout(task: str) -> SceneLayout:
    slide = task == "slide"
    return SceneLayout(
        table_geoms=("table0",) if slide else ("body:table0",), floor_geoms=("floor0",), table_z=0.4,
        lookat=(1.35, 0.75, 0.45), azimuth_offset=0.0, wall_pos=(-0.6, 0.75, 1.0), wall_size=(0.02, 3.0, 1.5),
        distractor_region=((1.1, 1.9), (0.35, 1.15)) if slide else ((1.09, 1.51), (0.43, 1.07)), hand_body=HAND_ROOT,
        wrist_eye=(-0.08, 0.0, 0.06), wrist_target=(0.06, 0.0, -0.25),
    )


def fetch_geom_labels(model: mujoco.MjModel, task: str) -> np.ndarray:
    name = lambda b: mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or ""  # noqa: E731
    hand_root = model.body(HAND_ROOT).id
    body_label = np.zeros(model.nbody, dtype=np.uint8)
    for b in range(1, model.nbody):
        n, a = name(b), b
        while a > 0 and a != hand_root:
            a = model.body_parentid[a]
        if a == hand_root:
            body_label[b] = labels.HAND
        elif n.startswith("robot0:"):
            body_label[b] = labels.ARM
        elif n == "object0":
            body_label[b] = labels.TARGET
        elif n == f"{PREFIX}goal":
            body_label[b] = labels.TARGET if task == "reach" else labels.REFERENCE
        elif n.startswith(f"{PREFIX}d"):
            body_label[b] = labels.DISTRACTOR
    return body_label[model.geom_bodyid]


class FetchSceneEnv(ExternalSceneEnv):
    """Gymnasium-Robotics Fetch under the CSOT Scene axis; see the module docstring for spaces, factors and success."""

    SUITE = "fetch-scene"
    TASKS = tuple(TASK_CLASSES)
    DEFAULT_TASKS = tuple(TASK_CLASSES)
    PROPRIO_DIM = 10
    STATE_DIM = 28
    action_dim = 4

    def _build_native(self, task: str) -> NativeTask:
        module, cls_name = TASK_CLASSES[task]
        cls = getattr(require(module), cls_name)
        layout, split, n_slots, size = _layout(task), self.split, self.n_slots, self.image_size

        def _initialize_simulation(native):  # the native method, on a model with the CSOT elements added
            spec = mujoco.MjSpec.from_file(native.fullpath)
            add_scene_elements(spec, layout, split, n_slots, goal_marker=True)
            native.model = spec.compile()
            native.data = mujoco.MjData(native.model)
            native._model_names = native._utils.MujocoModelNames(native.model)
            native.model.vis.global_.offwidth = max(native.width, size)
            native.model.vis.global_.offheight = max(native.height, size)
            native._env_setup(initial_qpos=native.initial_qpos)
            native.initial_time = native.data.time
            native.initial_qpos = np.copy(native.data.qpos)
            native.initial_qvel = np.copy(native.data.qvel)

        env = type(f"CSOT{cls.__name__}", (cls,), {"_initialize_simulation": _initialize_simulation})()
        handles = SceneHandles(env.model, layout, split, n_slots)
        native = NativeTask(task=task, env=env, model=env.model, data=env.data, handles=handles,
                            geom_labels=fetch_geom_labels(env.model, task))
        self._native_reset(native, 0)
        handles.set_wrist_camera(env.data)
        return native

    def _native_reset(self, native: NativeTask, native_seed: int) -> None:
        env = native.env
        env._np_random = np.random.Generator(np.random.PCG64(native_seed))
        self._native_obs, _ = env.reset()

    _OBS_KEYS = ("observation", "achieved_goal", "desired_goal")

    def _extra_state(self) -> np.ndarray:
        """The native observation: observation, achieved goal and desired goal, concatenated."""
        return np.concatenate([np.asarray(self._native_obs[k], dtype=np.float64).ravel() for k in self._OBS_KEYS])

    def _set_extra_state(self, extra: np.ndarray) -> None:
        at, obs = 0, {}
        for k in self._OBS_KEYS:
            n = np.asarray(self._native_obs[k]).size
            obs[k], at = extra[at : at + n].copy(), at + n
        self._native_obs = obs

    def _native_step(self, native: NativeTask, action: np.ndarray) -> bool:
        self._native_obs, _, _, _, info = native.env.step(action)
        return bool(info["is_success"] > 0)

    def _keep_out(self, native: NativeTask) -> np.ndarray:
        env, d = native.env, native.data
        grip = d.site_xpos[native.model.site("robot0:grip").id][:2]
        points = [grip, np.asarray(env.goal)[:2]]
        if env.has_object:
            points.append(d.xpos[native.model.body("object0").id][:2])
        path = []
        for a, b in ((points[0], points[-1]), (points[-1], points[1])):
            for s in np.linspace(0.0, 1.0, 8):
                path.append((1 - s) * a + s * b)
        return np.concatenate([np.asarray(points), np.asarray(path)])

    def _goal(self, native: NativeTask):
        return np.asarray(native.env.goal)

    def _proprio(self, native: NativeTask) -> np.ndarray:
        o = self._native_obs["observation"]
        if native.task == "reach":
            return o[:10]
        return np.concatenate([o[0:3], o[9:11], o[20:23], o[23:25]])

    def _state(self, native: NativeTask) -> np.ndarray:
        o = self._native_obs["observation"]
        out = np.zeros(self.STATE_DIM)
        out[: len(o)] = o
        out[25:28] = self._native_obs["desired_goal"]
        return out

    def instruction(self, task: str) -> str:
        return INSTRUCTIONS[task]

    def max_steps(self, task: str) -> int:
        return MAX_STEPS[task]
