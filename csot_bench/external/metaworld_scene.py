"""MetaWorldSceneEnv (`CSOT/MetaWorld-Scene-v0`): Meta-World v3 tasks under the CSOT Scene axis.

The native env is the installed `metaworld` class of the task (`metaworld.env_dict.ENV_CLS_MAP`), goal observable,
built from its own XML with the CSOT scene elements added through MjSpec (`scene_factors.add_scene_elements`).

## Action space (native)
`Box(-1, 1, (4,), float32)`, at 80 Hz (5 physics steps of 2.5 ms):

| index | meaning                                  | range   | unit after scaling                  |
|-------|------------------------------------------|---------|-------------------------------------|
| 0-2   | end-effector (mocap) displacement x, y, z | [-1, 1] | x 0.01 m per step, world frame      |
| 3     | gripper effort                           | [-1, 1] | -1 open, +1 close                   |

Not the core suites' 7-D action: `env.action_dim == 4`, and csot-eval refuses agents whose action size differs.

## Observation space (`obs_mode="rgb"` default; `"rgbd"` adds depth and camera parameters as in the core suites)
| key                  | shape, dtype    | content                                                                  |
|----------------------|-----------------|--------------------------------------------------------------------------|
| `agentview_rgb`      | (S, S, 3) uint8 | upright third-person view, pose from the Scene axis (camera pools)       |
| `wrist_rgb`          | (S, S, 3) uint8 | upright view from the hand, looking ahead and down past the fingers       |
| `<cam>_mask`         | (S, S) uint8    | 0 background, 1 arm, 2 hand, 3 target, 4 reference, 5 distractor         |
| `proprio`            | (4,) float32    | 0-2 end-effector (TCP) position, world frame (m); 3 gripper opening (native, 0 closed .. 1 open) |
| `instruction`        | str             | the task's template                                                      |

Labels: hand = the `right_hand` subtree (gripper, claws, pads); arm = the rest of the Sawyer; target = the task's
movable bodies (with a joint: puck, door, drawer, window, button...), reference = its static fixtures and the goal
marker; for `reach` the goal marker is the target. `obs_mode="state"` returns the native 39-D goal-observable
vector (hand, gripper, objects, previous frame, goal), which Meta-World's scripted policies read.

## Randomizations
- Native: object and goal positions from Meta-World's own reset, driven by `native_seed` (its `seeded_rand_vec`
  generator, seeded from `self.np_random` every reset; the global `np.random` is never used).
- Scene (pools and bands of `csot_bench.factors.pools`, train and test disjoint, test graded by `level`): table and
  floor textures, a backdrop wall texture, key light (azimuth, elevation, intensity, tint; the three native
  lights stay as fill), third-person camera azimuth/elevation/distance about the table, distractors (count and
  shapes of the split's pool) on the table clear of the task's objects, goal and hand path.

## Success conditions
Meta-World's own `info["success"]` of the task; the episode terminates on success, and is truncated at the
native horizon (500 steps).
"""

from __future__ import annotations

import mujoco
import numpy as np

from csot_bench import labels
from csot_bench.external.base import ExternalSceneEnv, NativeTask, require
from csot_bench.external.scene_factors import PREFIX, SceneHandles, SceneLayout, add_scene_elements

DEFAULT_TASKS = ("reach-v3", "push-v3", "pick-place-v3", "door-open-v3", "drawer-open-v3", "drawer-close-v3",
                 "button-press-topdown-v3", "peg-insert-side-v3", "window-open-v3", "window-close-v3")
"""Meta-World's MT10 set."""
GOAL_MARKER_TASKS = ("reach-v3", "push-v3", "pick-place-v3", "reach-wall-v3", "push-wall-v3", "pick-place-wall-v3",
                     "push-back-v3")
"""Tasks whose goal is only a site (invisible to the renderer): a visual goal marker shows it."""
INSTRUCTIONS = {
    "reach-v3": "move the gripper to the red goal",
    "push-v3": "push the puck to the red goal",
    "pick-place-v3": "pick up the puck and place it at the red goal",
    "door-open-v3": "open the door",
    "drawer-open-v3": "open the drawer",
    "drawer-close-v3": "close the drawer",
    "button-press-topdown-v3": "press the button from the top",
    "peg-insert-side-v3": "insert the peg into the hole from the side",
    "window-open-v3": "slide the window open",
    "window-close-v3": "slide the window closed",
}
SCENE_BODIES = ("world", "tablelink", "RetainingWall")
LAYOUT = SceneLayout(
    table_geoms=("body:tablelink",), floor_geoms=("floor",), table_z=0.0, lookat=(0.0, 0.65, 0.05),
    azimuth_offset=90.0, wall_pos=(0.0, -1.2, 0.3), wall_size=(3.0, 0.02, 1.5),
    distractor_region=((-0.55, 0.55), (0.32, 0.92)), hand_body="hand",
    wrist_eye=(0.0, 0.05, 0.0), wrist_target=(0.0, 0.12, -0.2),
)


def metaworld_tasks() -> tuple[str, ...]:
    return tuple(require("metaworld.env_dict").ENV_CLS_MAP)


def _subtree(model: mujoco.MjModel, root: int) -> set[int]:
    out = {root}
    for b in range(model.nbody):
        a = b
        while a > 0:
            if a == root:
                out.add(b)
                break
            a = model.body_parentid[a]
    return out


def metaworld_geom_labels(model: mujoco.MjModel, task: str) -> np.ndarray:
    """geom -> mask label for a Meta-World model with the CSOT elements (see the module docstring)."""
    name = lambda b: mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or ""  # noqa: E731
    robot = _subtree(model, model.body("base").id)
    hand = _subtree(model, model.body("right_hand").id)
    body_label = np.zeros(model.nbody, dtype=np.uint8)
    for b in range(1, model.nbody):
        n = name(b)
        if b in hand:
            body_label[b] = labels.HAND
        elif b in robot or n == "mocap":
            body_label[b] = labels.ARM
        elif n in SCENE_BODIES:
            body_label[b] = labels.BACKGROUND
        elif n.startswith(PREFIX):
            if n.startswith(f"{PREFIX}d") or n.startswith(f"{PREFIX}distractor"):
                body_label[b] = labels.DISTRACTOR
            elif n == f"{PREFIX}goal":
                body_label[b] = labels.TARGET if task.startswith("reach") else labels.REFERENCE
        else:
            a, movable = b, False
            while a > 0:  # a body moves if it or an ancestor below the world has a joint
                movable |= model.body_jntnum[a] > 0
                a = model.body_parentid[a]
            body_label[b] = labels.TARGET if movable and not task.startswith("reach") else labels.REFERENCE
            if task.startswith("reach") and n == "obj":  # the reach puck plays no part in the task
                body_label[b] = labels.BACKGROUND
    return body_label[model.geom_bodyid]


class MetaWorldSceneEnv(ExternalSceneEnv):
    """Meta-World v3 under the CSOT Scene axis; see the module docstring for spaces, factors and success."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 80}
    SUITE = "metaworld-scene"
    DEFAULT_TASKS = DEFAULT_TASKS
    PROPRIO_DIM = 4
    STATE_DIM = 39
    action_dim = 4

    def __init__(self, split: str = "train", task: str | None = None, level: int = 2, **kwargs):
        self.TASKS = metaworld_tasks()
        super().__init__(split=split, task=task, level=level, **kwargs)

    def _build_native(self, task: str) -> NativeTask:
        from metaworld.env_dict import ENV_CLS_MAP

        layout, split, n_slots, size = LAYOUT, self.split, self.n_slots, self.image_size

        def _initialize_simulation(native):
            spec = mujoco.MjSpec.from_file(native.fullpath)
            add_scene_elements(spec, layout, split, n_slots, goal_marker=True)
            model = spec.compile()
            model.vis.global_.offwidth = max(model.vis.global_.offwidth, native.width, size)
            model.vis.global_.offheight = max(model.vis.global_.offheight, native.height, size)
            return model, mujoco.MjData(model)

        cls = ENV_CLS_MAP[task]
        env = type(f"CSOT{cls.__name__}", (cls,), {"_initialize_simulation": _initialize_simulation})()
        env._partially_observable = False  # goal observable, as the scripted policies need
        del env.sawyer_observation_space  # a cached property: recompute it for the new observability
        env._set_task_called = True
        env._freeze_rand_vec = False
        env.seeded_rand_vec = True  # reset positions from env.np_random, never the global np.random
        handles = SceneHandles(env.model, layout, split, n_slots)
        native = NativeTask(task=task, env=env, model=env.model, data=env.data, handles=handles,
                            geom_labels=metaworld_geom_labels(env.model, task))
        self._native_reset(native, 0)
        handles.set_wrist_camera(env.data)
        return native

    def _native_reset(self, native: NativeTask, native_seed: int) -> None:
        env = native.env
        env._np_random = np.random.Generator(np.random.PCG64(native_seed))
        env._last_rand_vec = None
        self._native_obs, _ = env.reset()

    def _native_snapshot(self) -> dict:
        env = self.native.env
        return {**super()._native_snapshot(), "curr_path_length": env.curr_path_length,
                "prev_obs": np.copy(env._prev_obs),
                "last_stable_obs": None if env._last_stable_obs is None else np.copy(env._last_stable_obs)}

    def _native_restore(self, snap: dict) -> None:
        super()._native_restore(snap)
        env = self.native.env
        env.curr_path_length, env._prev_obs, env._last_stable_obs = snap["curr_path_length"], snap["prev_obs"], snap["last_stable_obs"]

    def _extra_state(self) -> np.ndarray:
        """The native step count, the frame-stacked previous observation, the current observation and the last
        stable one (a flag, then its values or zeros)."""
        env = self.native.env
        last = env._last_stable_obs
        has_last = last is not None
        last = np.asarray(last, dtype=np.float64) if has_last else np.zeros(len(self._native_obs))
        return np.concatenate(
            [[float(env.curr_path_length)], env._prev_obs, self._native_obs, [float(has_last)], last]
        ).astype(np.float64)

    def _set_extra_state(self, extra: np.ndarray) -> None:
        env = self.native.env
        n_prev, n_obs = len(env._prev_obs), len(self._native_obs)
        env.curr_path_length = int(extra[0])
        env._prev_obs = extra[1 : 1 + n_prev].copy()
        self._native_obs = extra[1 + n_prev : 1 + n_prev + n_obs].copy()
        rest = extra[1 + n_prev + n_obs :]
        env._last_stable_obs = rest[1:].copy() if rest[0] else None

    def _native_step(self, native: NativeTask, action: np.ndarray) -> bool:
        self._native_obs, _, _, _, info = native.env.step(action)
        return bool(info["success"] > 0)

    def _keep_out(self, native: NativeTask) -> np.ndarray:
        env, m, d = native.env, native.model, native.data
        points = [np.asarray(env.hand_init_pos)[:2], np.asarray(env._target_pos)[:2]]
        if env.obj_init_pos is not None:
            points.append(np.asarray(env.obj_init_pos)[:2])
        for b in range(1, m.nbody):  # every task body (fixtures and objects)
            if native.geom_labels[m.geom_bodyid == b].size and native.geom_labels[m.geom_bodyid == b][0] in (labels.TARGET, labels.REFERENCE):
                points.append(d.xpos[b, :2])
        path = []  # the hand's way: hand start -> each task point
        for p in points[1:]:
            for s in np.linspace(0.0, 1.0, 8):
                path.append((1 - s) * points[0] + s * p)
        return np.concatenate([np.asarray(points), np.asarray(path)])

    def _goal(self, native: NativeTask):
        return np.asarray(native.env._target_pos) if native.task in GOAL_MARKER_TASKS else None

    def _proprio(self, native: NativeTask) -> np.ndarray:
        return np.asarray(self._native_obs[:4])

    def _state(self, native: NativeTask) -> np.ndarray:
        return np.asarray(self._native_obs)

    def instruction(self, task: str) -> str:
        return INSTRUCTIONS.get(task, "do the task: " + task.removesuffix("-v3").replace("-", " "))

    def max_steps(self, task: str) -> int:
        return 500
