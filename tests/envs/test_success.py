"""Success predicates, checked by setting simulator states: placed and settled succeeds; hovering, dropped past
the goal or tipped over does not."""

import gymnasium as gym
import numpy as np
import pytest

import csot_bench  # noqa: F401
from csot_bench.factors import pools
from csot_bench.sim import geometry
from csot_bench.tasks.base import RELATION_DIRECTIONS


def _env_with(task, predicate=lambda e: True, split="train"):
    env = gym.make("CSOT/Scene-v0", split=split, task=task, obs_mode="state").unwrapped
    for seed in range(50):
        env.reset(seed=seed)
        if predicate(env):
            return env
    raise AssertionError(f"no episode of {task} satisfies the predicate")


def _upright_target(env):
    cat = pools.OBJECT_CATEGORIES[env.episode.objects[0].category]
    return cat.upright and cat.shape != "box"


def _place(env, i, xy, z_bottom, quat=(1.0, 0, 0, 0)):
    adr = env.scene.obj_qpos[i]
    env.data.qpos[adr : adr + 3] = [xy[0], xy[1], z_bottom + env.scene.rest_height[i]]
    env.data.qpos[adr + 3 : adr + 7] = quat
    env.data.qvel[env.scene.obj_dof[i] : env.scene.obj_dof[i] + 6] = 0
    env.set_state(env.get_state())  # forward with the new positions


def _lift_arm(env):
    """Move the gripper out of the way (up), opened."""
    for _ in range(6):
        env.step(np.array([0, 0, 1, 0, 0, 0, -1], np.float32))


def _settle(env, steps=12):
    for _ in range(steps):
        _, _, terminated, _, info = env.step(np.array([0, 0, 0, 0, 0, 0, -1], np.float32))
        if terminated:
            return True
    return info["success"]


def _holds_now(env):
    env.view.invalidate()
    return env._task.success(env.view, env.episode.relation, env._upright, env._log)


def test_place_on_placed_and_settled_succeeds():
    env = _env_with("place-on")
    _lift_arm(env)
    _place(env, 0, env.view.pos(1)[:2], env.view.top(1) + 0.002)
    assert _settle(env)


def test_place_on_hovering_or_dropped_past_is_not_success():
    env = _env_with("place-on")
    _lift_arm(env)
    _place(env, 0, env.view.pos(1)[:2], env.view.top(1) + 0.05)  # hovering 5 cm above the plate
    assert not _holds_now(env)
    beside = env.view.pos(1)[:2] + [0, env.view.footprint[1] + env.view.footprint[0] + 0.02]
    _place(env, 0, beside, 0.0)  # dropped past the receptacle, on the table
    assert not _settle(env)


def test_place_on_tipped_over_is_not_success():
    env = _env_with("place-on", _upright_target)
    _lift_arm(env)
    lying = geometry.quat_from_rotvec([np.pi / 2, 0, 0])
    _place(env, 0, env.view.pos(1)[:2], env.view.top(1) + 0.03, lying)
    assert not _settle(env, 20)


def test_place_in_inside_succeeds_and_on_the_rim_does_not():
    env = _env_with("place-in")
    _lift_arm(env)
    _place(env, 0, env.view.pos(1)[:2], env.view.pos(1)[2] + 0.009)
    assert _settle(env)
    _place(env, 0, env.view.pos(1)[:2], env.view.top(1) + 0.06)  # hovering above the bin
    assert not _holds_now(env)


def test_stack_on_top_succeeds_beside_does_not():
    env = _env_with("stack")
    _lift_arm(env)
    _place(env, 0, env.view.pos(1)[:2], env.view.top(1) + 0.002)
    assert _settle(env)
    env2 = _env_with("stack")
    _lift_arm(env2)
    _place(env2, 0, env2.view.pos(1)[:2] + [0.12, 0.0], 0.0)
    assert not _settle(env2)


@pytest.mark.parametrize("task", ["place-beside", "push"])
def test_spatial_relation_right_side_succeeds_wrong_side_does_not(task):
    env = _env_with(task, lambda e: e.episode.relation in ("left of", "in front of"))
    _lift_arm(env)
    u = np.asarray(RELATION_DIRECTIONS[env.episode.relation])
    gap = env.view.footprint[0] + env.view.footprint[1] + 0.03
    _place(env, 0, env.view.pos(1)[:2] + u * gap, 0.0)
    assert _settle(env)
    env2 = _env_with(task, lambda e: e.episode.relation in ("left of", "in front of"))
    _lift_arm(env2)
    _place(env2, 0, env2.view.pos(1)[:2] - u * gap, 0.0)  # the opposite side
    assert not _settle(env2)


def test_lift_needs_a_grasp_not_just_height():
    env = _env_with("lift")
    _lift_arm(env)
    _place(env, 0, env.view.pos(0)[:2], 0.12)  # floating 12 cm up without a grasp (frozen, not stepped)
    assert not _holds_now(env)


def test_reach_needs_contact():
    env = _env_with("reach")
    assert not _holds_now(env)  # at home, 10+ cm above everything
