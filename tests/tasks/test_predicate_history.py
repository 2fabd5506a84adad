"""The episode log the predicates read: rest poses, a push's history, pickling; checked through the env's steps."""

import pickle

import numpy as np

from csot_bench.audit import tasks as audit
from csot_bench.tasks.base import REFERENCE, STAY_DISTANCE, TARGET

HOLD = np.array([0, 0, 0, 0, 0, 0, -1], np.float32)


def _settle(env, steps=15):
    info = {"success": False}
    for _ in range(steps):
        _, _, terminated, _, info = env.step(HOLD)
        if terminated:
            break
    return info["success"]


def _fresh(env):
    env.reset(options={"episode": env.episode})
    audit.gripper_away(env)
    return env


def test_push_that_lifted_the_object_fails_where_a_slide_succeeds():
    env = audit.audit_env("push")
    _fresh(env)
    audit.put(env, TARGET, audit.relation_xy(env, "left of", 0.03), 0.0)
    assert _settle(env)  # slid there (teleported along the table): a push

    _fresh(env)
    start = env.view.pos(TARGET)[:2].copy()
    audit.put(env, TARGET, start, 0.10)  # picked up 10 cm for a step
    env.step(HOLD)
    assert env._log.max_bottom > 0.05
    audit.put(env, TARGET, audit.relation_xy(env, "left of", 0.03), 0.0)
    assert not _settle(env)
    env.close()


def test_stack_base_must_stay_where_it_stood():
    env = audit.audit_env("stack")
    _fresh(env)
    audit.put(env, TARGET, env.view.pos(REFERENCE)[:2], audit.top_z(env, REFERENCE))
    assert _settle(env)

    _fresh(env)
    audit.handled(env, REFERENCE)  # the robot carried the base 5 cm
    audit.put(env, REFERENCE, env.view.pos(REFERENCE)[:2] + [0.05, 0.0], 0.0, env.view.quat(REFERENCE).copy())
    audit.put(env, TARGET, env.view.pos(REFERENCE)[:2], audit.top_z(env, REFERENCE))
    assert not _settle(env)
    env.close()


def test_rest_pose_follows_an_untouched_object_and_freezes_at_first_touch():
    env = audit.audit_env("place-beside")
    _fresh(env)
    log = env._log
    d = audit._upright_distractor(env)
    # rolling away on its own (touching only the table): its rest pose follows
    audit.put(env, d, env.view.pos(d)[:2] + [0.05, 0.0], 0.0, env.view.quat(d).copy())
    log.record(env.view)
    assert not log.touched[d] and not log.moved(env.view, d)
    # the target touches it: from now on it must stay
    for gap in np.arange(env.view.footprint[d] + env.view.footprint[TARGET], 0.0, -0.001):
        audit.put(env, TARGET, env.view.pos(d)[:2] + [0.0, gap], 0.0)
        if env.view.touching(TARGET, d):
            break
    assert env.view.touching(TARGET, d)
    log.record(env.view)
    assert log.touched[d]
    audit.put(env, d, env.view.pos(d)[:2] + [0.0, -1.5 * STAY_DISTANCE], 0.0, env.view.quat(d).copy())
    log.record(env.view)
    assert log.moved(env.view, d) and not log.others_stayed(env.view)
    env.close()


def test_log_survives_pickling_mid_episode():
    env = audit.audit_env("push")
    _fresh(env)
    audit.put(env, TARGET, env.view.pos(TARGET)[:2], 0.10)
    env.step(HOLD)
    copy = pickle.loads(pickle.dumps(env))
    assert copy._log.to_dict() == env._log.to_dict()
    assert copy._log.max_bottom > 0.05
    env.close()
    copy.close()
