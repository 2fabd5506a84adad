"""Adversarial audit of the success predicates (`python -m csot_bench.audit.tasks`).

Each case builds one simulator state by writing object and robot positions into the env's `data` (no expert, no
policy) on a fixed episode of the task, optionally records a history of earlier states in the episode's log (a
push that lifted the object on its way, a reference the robot has touched), and evaluates the task's predicate the
way the env does after a step. It prints per task: case, expected and reported success; it exits 1 when any case
disagrees. States are frozen (velocities zero, contacts from `mj_forward`): objects are sunk 0.5 mm into their
supports so that the contacts exist.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Callable

import mujoco
import numpy as np

from csot_bench.factors import pools
from csot_bench.sim import geometry
from csot_bench.tasks.base import REFERENCE, RELATION_DIRECTIONS, TARGET

SINK = 0.0005
"""Depth (m) an object is sunk into its support so that the contact exists in a frozen state."""


@dataclasses.dataclass(frozen=True)
class Case:
    task: str
    name: str
    expected: bool
    build: Callable
    """build(env) edits the state of the reset env; it may return a relation to evaluate instead of the episode's."""


@dataclasses.dataclass(frozen=True)
class Result:
    task: str
    name: str
    expected: bool
    reported: bool

    @property
    def ok(self) -> bool:
        return self.expected == self.reported


# --- episodes ----------------------------------------------------------------------------------------------------
def _category(obj):
    table = pools.DISTRACTORS if obj.role == "distractor" else pools.OBJECT_CATEGORIES
    return table.get(obj.category) or pools.RECEPTACLES.get(obj.category)


def _tall_upright(env) -> bool:
    """The target has an upright pose and is taller than wide (lying on its side differs from standing)."""
    cat = _category(env.episode.objects[TARGET])
    height = env.scene.rest_height[TARGET] + env.scene.top_height[TARGET]
    return cat.upright and cat.shape != "box" and height > 2 * env.scene.half_xy[TARGET].min() + 0.01


def _upright_distractor(env) -> int | None:
    for i, obj in enumerate(env.episode.objects):
        if obj.role == "distractor" and _category(obj).upright:
            return i
    return None


NEEDS = {
    "reach": lambda e: _tall_upright(e) and _upright_distractor(e) is not None,
    "lift": lambda e: _upright_distractor(e) is not None and e.episode.objects[TARGET].category != "ball",
    "place-on": _tall_upright,
    "place-in": _tall_upright,
    "place-beside": lambda e: (
        e.episode.relation == "left of" and _tall_upright(e) and _upright_distractor(e) is not None
    ),
    "push": lambda e: e.episode.relation == "left of" and _tall_upright(e) and _upright_distractor(e) is not None,
    "stack": lambda e: _upright_distractor(e) is not None,
}
"""What an audit episode of each task needs (an upright target that can lie on its side, a distractor, ...)."""


def audit_env(task: str, seeds: range = range(400)):
    """A state-mode Scene/train env of `task`, reset to the first seeded episode that suits the task's cases."""
    import gymnasium as gym

    import csot_bench  # noqa: F401  (registers the envs)

    env = gym.make("CSOT/Scene-v0", split="train", task=task, obs_mode="state").unwrapped
    for seed in seeds:
        env.reset(seed=seed)
        if NEEDS[task](env):
            return env
    raise RuntimeError(f"no audit episode of {task!r} in seeds {seeds}")


# --- writing states ----------------------------------------------------------------------------------------------
def _points(env, i: int, quat) -> np.ndarray:
    points = np.concatenate([env.scene._geom_points(g) for g in env.scene.obj_geoms[i]])
    return points @ geometry.mat_from_quat(np.asarray(quat, dtype=np.float64)).T


def put(env, i: int, xy, z_low: float = 0.0, quat=(1.0, 0.0, 0.0, 0.0)) -> None:
    """Object `i` at table position `xy` with its lowest point SINK below `z_low`, orientation `quat`, at rest."""
    low = _points(env, i, quat)[:, 2].min()
    adr, dof = env.scene.obj_qpos[i], env.scene.obj_dof[i]
    env.data.qpos[adr : adr + 3] = [xy[0], xy[1], z_low - SINK - low]
    env.data.qpos[adr + 3 : adr + 7] = quat
    env.data.qvel[dof : dof + 6] = 0.0
    forward(env)


def top_z(env, i: int) -> float:
    """Height of object `i`'s highest point in its current pose."""
    return float(env.view.pos(i)[2] + _points(env, i, env.view.quat(i))[:, 2].max())


def support_z(env, i: int, xy) -> float:
    """Height of object `i`'s upper surface at table position `xy` (a ray cast straight down, which must meet
    object `i` first)."""
    geom = np.array([-1], dtype=np.int32)
    start, down = np.array([xy[0], xy[1], 1.0]), np.array([0.0, 0.0, -1.0])
    dist = mujoco.mj_ray(env.scene.model, env.data, start, down, None, 0, -1, geom)
    if dist < 0 or geom[0] not in env.scene.obj_geoms[i]:
        raise RuntimeError(f"audit: object {i} is not the first surface below {xy}")
    return float(1.0 - dist)


def settle_all(env) -> None:
    """Every object sunk SINK into the table at its reset pose (reset drops them from 0.5 mm above)."""
    for i in range(len(env.episode.objects)):
        put(env, i, env.view.pos(i)[:2].copy(), 0.0, env.view.quat(i).copy())


def forward(env) -> None:
    mujoco.mj_forward(env.scene.model, env.data)
    env.view.invalidate()


def lying(axis=(1.0, 0.0, 0.0)) -> np.ndarray:
    """Orientation of an object tipped over onto its side (90 degrees about a horizontal axis)."""
    return geometry.quat_from_rotvec(np.asarray(axis, dtype=np.float64) * (np.pi / 2))


def handled(env, *objects: int) -> None:
    """Mark `objects` as touched by the robot earlier in the episode (their rest poses stay the reset ones)."""
    env._log.touched[list(objects)] = True


def _finger_points(env) -> np.ndarray:
    s, d = env.scene, env.data
    geoms = [*s.finger_geoms[1], *s.finger_geoms[2]]
    bodies = [s.model.geom_bodyid[g] for g in geoms]
    return np.concatenate([s._geom_points(g) @ d.xmat[b].reshape(3, 3).T + d.xpos[b] for g, b in zip(geoms, bodies)])


def gripper_to(env, xyz, half_width: float) -> None:
    """Arm joints (damped least squares on the grip site, pointing down as at home) putting the grip site at
    `xyz`, fingers at `half_width` (m from the centre each), all at rest."""
    s, m, d = env.scene, env.scene.model, env.data
    d.qpos[s.arm_qpos] = s.home_qpos
    forward(env)
    goal_rot = d.site_xmat[s.grip_site].copy()
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    lo, hi = m.jnt_range[[m.dof_jntid[i] for i in s.arm_dof]].T
    q_goal, q_now, local = np.zeros(4), np.zeros(4), np.zeros(3)
    mujoco.mju_mat2Quat(q_goal, goal_rot)
    for _ in range(300):
        err = np.zeros(6)
        err[:3] = np.asarray(xyz) - d.site_xpos[s.grip_site]
        mujoco.mju_mat2Quat(q_now, d.site_xmat[s.grip_site])
        mujoco.mju_subQuat(local, q_goal, q_now)
        err[3:] = d.site_xmat[s.grip_site].reshape(3, 3) @ local  # to the world frame of the Jacobian
        if np.abs(err).max() < 1e-7:
            break
        mujoco.mj_jacSite(m, d, jacp, jacr, s.grip_site)
        jac = np.vstack([jacp[:, s.arm_dof], jacr[:, s.arm_dof]])
        step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
        d.qpos[s.arm_qpos] = np.clip(d.qpos[s.arm_qpos] + np.clip(step, -0.2, 0.2), lo, hi)
        forward(env)
    d.qpos[s.finger_qpos] = [half_width, -half_width]
    d.qvel[:] = 0.0
    forward(env)


def fingertips_to(env, xy, z_tip: float, half_width: float = 0.0) -> None:
    """Grip site above `xy` with the fingers' lowest point SINK below `z_tip`."""
    gripper_to(env, (xy[0], xy[1], z_tip + 0.05), half_width)
    below = env.view.ee_pos()[2] - _finger_points(env)[:, 2].min()
    gripper_to(env, (xy[0], xy[1], z_tip - SINK + below), half_width)


def gripper_away(env) -> None:
    gripper_to(env, (-0.1, 0.0, 0.35), 0.04)


def pinch(env, i: int, site_z: float) -> None:
    """Object `i` upright between the finger pads at grip-site height `site_z` above its start, pads sunk SINK."""
    xy = env.view.pos(i)[:2].copy()
    gripper_to(env, (xy[0], xy[1], site_z), 0.04)
    pads = [env.scene.finger_geoms[k][-1] for k in (1, 2)]
    pad_z = float(env.data.geom_xpos[pads, 2].mean())
    put(env, i, xy, pad_z - (env.scene.rest_height[i] + env.scene.top_height[i]) / 2 + SINK)
    half = float(np.abs(_points(env, i, env.view.quat(i))[:, 1]).max())  # the fingers close along y
    pad_half = float(env.scene.model.geom_size[pads[0], 1])
    offset = float(abs(env.data.geom_xpos[pads[0], 1] - xy[1])) - 0.04  # pad centre from the slide, at 0.04 open
    gripper_to(env, (xy[0], xy[1], site_z), half - SINK - offset + pad_half)


def relation_xy(env, relation: str, gap: float, degrees: float = 0.0) -> np.ndarray:
    """Target position `degrees` off `relation`'s axis about the reference, free gap `gap` between footprints."""
    radii = env._log.radius
    base = math.atan2(*RELATION_DIRECTIONS[relation][::-1]) + math.radians(degrees)
    distance = radii[TARGET] + radii[REFERENCE] + gap
    return env._log.start_pos[REFERENCE][:2] + distance * np.array([math.cos(base), math.sin(base)])


def evaluate(env, relation: str | None = None) -> bool:
    """The predicate as the env evaluates it after a step: record the state in the log, then check."""
    env._log.record(env.view)
    relation = env.episode.relation if relation is None else relation
    return bool(env._task.success(env.view, relation, env._upright, env._log))


# --- the cases ---------------------------------------------------------------------------------------------------
def _reach_cases() -> list[Case]:
    def touch(env):
        gripper_away(env)
        fingertips_to(env, env.view.pos(TARGET)[:2], top_z(env, TARGET))

    def above(env):
        gripper_away(env)
        fingertips_to(env, env.view.pos(TARGET)[:2], top_z(env, TARGET) + 0.03)

    def tipped(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(TARGET)[:2], 0.0, lying())
        fingertips_to(env, env.view.pos(TARGET)[:2], top_z(env, TARGET))

    def pushed(env):
        handled(env, TARGET)
        gripper_away(env)
        put(env, TARGET, env.view.pos(TARGET)[:2] + [0.04, 0.0], 0.0)
        fingertips_to(env, env.view.pos(TARGET)[:2], top_z(env, TARGET))

    def distractor_knocked(env):
        d = _upright_distractor(env)
        handled(env, d)
        put(env, d, env.view.pos(d)[:2], 0.0, lying())
        touch(env)

    return [
        Case("reach", "fingertips on the target's top, hand still", True, touch),
        Case("reach", "gripper 3 cm above the target", False, above),
        Case("reach", "touching the target, which lies on its side", False, tipped),
        Case("reach", "touching the target after pushing it 4 cm", False, pushed),
        Case("reach", "touching the target, a distractor knocked over", False, distractor_knocked),
    ]


def _lift_cases() -> list[Case]:
    def lifted(env):
        pinch(env, TARGET, env.view.pos(TARGET)[2] + 0.15)

    def on_fingertips(env):
        # closed fingers pressing on the target's top while it hangs in the air: both fingers touch, no pinch
        gripper_away(env)
        xy = env.view.pos(TARGET)[:2].copy()
        put(env, TARGET, xy, 0.12)
        fingertips_to(env, xy, top_z(env, TARGET), half_width=0.0)

    def floating(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(TARGET)[:2], 0.12)

    def low(env):
        pinch(env, TARGET, env.view.pos(TARGET)[2] + 0.05)

    def resting_on_object(env):
        d = _upright_distractor(env)
        lifted(env)
        bottom = float(env.view.pos(TARGET)[2] + _points(env, TARGET, env.view.quat(TARGET))[:, 2].min())
        height = float(np.ptp(_points(env, d, env.view.quat(d))[:, 2]))
        put(env, d, env.view.pos(TARGET)[:2], bottom + 2 * SINK - height, env.view.quat(d).copy())
        # only the contact counts here: the distractor's rest pose is where it now is
        env._log.start_pos[d], env._log.start_quat[d] = env.view.pos(d), env.view.quat(d)
        handled(env, d)

    def distractor_knocked(env):
        d = _upright_distractor(env)
        handled(env, d)
        put(env, d, env.view.pos(d)[:2], 0.0, lying())
        lifted(env)

    def one_finger(env):
        lifted(env)
        q = env.data.qpos[env.scene.finger_qpos].copy()
        env.data.qpos[env.scene.finger_qpos] = [q[0], -0.04]
        forward(env)

    return [
        Case("lift", "pinched between the pads, 10+ cm up", True, lifted),
        Case("lift", "closed fingertips on the top of a hanging target", False, on_fingertips),
        Case("lift", "floating 12 cm up, no contact", False, floating),
        Case("lift", "pinched, only 2 cm up", False, low),
        Case("lift", "pinched and high, a distractor touching its bottom", False, resting_on_object),
        Case("lift", "pinched and high, a distractor knocked over", False, distractor_knocked),
        Case("lift", "one finger touching, the other open", False, one_finger),
    ]


def _receptacle_top(env) -> float:
    """Height of the reference's upper surface at its centre (a plate's or tray's floor, not its rim)."""
    return support_z(env, REFERENCE, env.view.pos(REFERENCE)[:2])


def _place_on_cases() -> list[Case]:
    def placed(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(REFERENCE)[:2], _receptacle_top(env))

    def hovering(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(REFERENCE)[:2], _receptacle_top(env) + 0.05)

    def beside(env):
        gripper_away(env)
        r = env.view.pos(REFERENCE)[:2]
        put(env, TARGET, r + [0.0, env.view.footprint[REFERENCE] + env.view.footprint[TARGET] + 0.02], 0.0)

    def receptacle_moved(env):
        handled(env, REFERENCE)
        gripper_away(env)
        put(env, REFERENCE, env.view.pos(REFERENCE)[:2] + [0.06, 0.0], 0.0, env.view.quat(REFERENCE).copy())
        placed(env)

    def lying_down(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(REFERENCE)[:2], _receptacle_top(env), lying())

    def still_held(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(REFERENCE)[:2], _receptacle_top(env))
        xy = env.view.pos(TARGET)[:2].copy()
        fingertips_to(env, xy, top_z(env, TARGET), half_width=0.0)

    return [
        Case("place-on", "resting upright on the receptacle, released", True, placed),
        Case("place-on", "hovering 5 cm above the receptacle", False, hovering),
        Case("place-on", "on the table beside the receptacle", False, beside),
        Case("place-on", "on the receptacle after moving it 6 cm", False, receptacle_moved),
        Case("place-on", "lying on its side on the receptacle", False, lying_down),
        Case("place-on", "on the receptacle, the gripper still on it", False, still_held),
    ]


def _place_in_cases() -> list[Case]:
    def floor(env):
        return float(env.view.pos(REFERENCE)[2] + 0.008)

    def inside(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(REFERENCE)[:2], floor(env))

    def on_side(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(REFERENCE)[:2], floor(env), lying())

    def above_rim(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(REFERENCE)[:2], _receptacle_top(env) + 0.03)

    def bin_moved(env):
        handled(env, REFERENCE)
        gripper_away(env)
        put(env, REFERENCE, env.view.pos(REFERENCE)[:2] + [0.0, 0.06], 0.0, env.view.quat(REFERENCE).copy())
        inside(env)

    def beside(env):
        gripper_away(env)
        r = env.view.pos(REFERENCE)[:2]
        put(env, TARGET, r + [0.0, env.view.footprint[REFERENCE] + env.view.footprint[TARGET] + 0.02], 0.0)

    return [
        Case("place-in", "standing upright inside the receptacle", True, inside),
        Case("place-in", "lying on its side inside the receptacle", False, on_side),
        Case("place-in", "3 cm above the rim", False, above_rim),
        Case("place-in", "inside after moving the receptacle 6 cm", False, bin_moved),
        Case("place-in", "on the table beside the receptacle", False, beside),
    ]


def _relation_cases(task: str) -> list[Case]:
    def at(gap, degrees=0.0, quat=(1.0, 0.0, 0.0, 0.0), relation=None):
        def build(env):
            gripper_away(env)
            put(env, TARGET, relation_xy(env, "left of", gap, degrees), 0.0, quat)
            return relation

        return build

    def reference_moved(env):
        handled(env, REFERENCE)
        gripper_away(env)
        t = env.view.pos(TARGET)[:2].copy()
        # the reference brought to the untouched target, so that the target is left of it
        radii = env._log.radius
        put(env, REFERENCE, t - np.array([0.0, radii[TARGET] + radii[REFERENCE] + 0.03]), 0.0)

    def distractor_knocked(env):
        d = _upright_distractor(env)
        handled(env, d)
        put(env, d, env.view.pos(d)[:2], 0.0, lying())
        at(0.03)(env)

    near = 0.005
    cases = [
        Case(task, "on the axis, 3 cm gap, upright", True, at(0.03)),
        Case(task, "25 degrees off the axis, 3 cm gap", True, at(0.03, 25.0)),
        Case(task, "55 degrees off the axis, 0.5 cm gap", False, at(near, 55.0)),
        Case(task, "45 degrees between left of and behind, as 'left of'", False, at(near, 45.0, relation="left of")),
        Case(task, "45 degrees between left of and behind, as 'behind'", False, at(near, 45.0, relation="behind")),
        Case(task, "on the axis, 8 cm gap", False, at(0.08)),
        Case(task, "on the axis, 3 cm gap, lying on its side", False, at(0.03, quat=lying())),
        Case(task, "the reference moved next to the untouched target", False, reference_moved),
        Case(task, "on the axis, a distractor knocked over", False, distractor_knocked),
    ]
    if task == "push":

        def slid(env):
            start = env.view.pos(TARGET)[:2].copy()
            gripper_away(env)
            goal = relation_xy(env, "left of", 0.03)
            for s in np.linspace(0.0, 1.0, 6):
                put(env, TARGET, start + s * (goal - start), 0.0)
                env._log.record(env.view)

        def carried(height, steps):
            def build(env):
                start = env.view.pos(TARGET)[:2].copy()
                gripper_away(env)
                goal = relation_xy(env, "left of", 0.03)
                for k in range(steps):
                    put(env, TARGET, start + (k + 1) / (steps + 1) * (goal - start), height)
                    env._log.record(env.view)
                put(env, TARGET, goal, 0.0)

            return build

        cases += [
            Case(task, "slid along the table to 3 cm left of the reference", True, slid),
            Case(task, "hopped 1 cm for 2 steps on the way", True, carried(0.01, 2)),
            Case(task, "picked up 10 cm and set down at the goal", False, carried(0.10, 5)),
            Case(task, "carried 1.5 cm above the table for 6 steps", False, carried(0.015, 6)),
        ]
    return cases


def _stack_cases() -> list[Case]:
    def on_top(dx=0.0):
        def build(env):
            gripper_away(env)
            put(env, TARGET, env.view.pos(REFERENCE)[:2] + [dx, 0.0], top_z(env, REFERENCE))

        return build

    def base_moved(distance):
        def build(env):
            handled(env, REFERENCE)
            gripper_away(env)
            put(env, REFERENCE, env.view.pos(REFERENCE)[:2] + [distance, 0.0], 0.0, env.view.quat(REFERENCE).copy())
            on_top()(env)

        return build

    def base_lying(env):
        handled(env, REFERENCE)
        gripper_away(env)
        put(env, REFERENCE, env.view.pos(REFERENCE)[:2], 0.0, lying())
        on_top()(env)

    def beside(env):
        gripper_away(env)
        put(env, TARGET, env.view.pos(REFERENCE)[:2] + [0.0, 0.1], 0.0)

    def distractor_knocked(env):
        d = _upright_distractor(env)
        handled(env, d)
        put(env, d, env.view.pos(d)[:2], 0.0, lying())
        on_top()(env)

    return [
        Case("stack", "centred on the base's top, upright, released", True, on_top()),
        Case("stack", "on top of the base, nudged 1 cm", True, base_moved(0.01)),
        Case("stack", "on top of the base after moving it 5 cm", False, base_moved(0.05)),
        Case("stack", "on top of the base lying on its side", False, base_lying),
        Case("stack", "off the base's axis by its footprint radius", False, on_top(0.03)),
        Case("stack", "on the table beside the base", False, beside),
        Case("stack", "on top of the base, a distractor knocked over", False, distractor_knocked),
    ]


def cases() -> list[Case]:
    """Every audit case, task by task."""
    return [
        *_reach_cases(),
        *_lift_cases(),
        *_place_on_cases(),
        *_place_in_cases(),
        *_relation_cases("place-beside"),
        *_relation_cases("push"),
        *_stack_cases(),
    ]


def run_cases(selected: list[Case] | None = None, predicate: Callable | None = None) -> list[Result]:
    """Evaluate `selected` cases (default all); `predicate(env, relation)` replaces `evaluate` when given."""
    selected = cases() if selected is None else selected
    envs: dict = {}
    results = []
    try:
        for case in selected:
            if case.task not in envs:
                envs[case.task] = audit_env(case.task)
            env = envs[case.task]
            env.reset(options={"episode": env.episode})
            settle_all(env)
            gripper_away(env)
            relation = case.build(env)
            reported = (predicate or evaluate)(env, relation)
            results.append(Result(case.task, case.name, case.expected, bool(reported)))
    finally:
        for env in envs.values():
            env.close()
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tasks", nargs="+", help="only these tasks")
    args = parser.parse_args(argv)
    selected = [c for c in cases() if not args.tasks or c.task in args.tasks]
    results = run_cases(selected)
    task = None
    for r in results:
        if r.task != task:
            task = r.task
            print(f"\n{task}")
            print(f"  {'case':60s} expected  reported")
        flag = "" if r.ok else "   <-- disagrees"
        print(f"  {r.name:60s} {str(r.expected):8s}  {str(r.reported):8s}{flag}")
    bad = [r for r in results if not r.ok]
    print(f"\n{len(results) - len(bad)}/{len(results)} cases agree")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
