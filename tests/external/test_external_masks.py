"""Label masks of the external suites: the target's label covers its projected position, distractors and robot
are labelled, labels stay in the documented set."""

import gymnasium as gym
import numpy as np
import pytest

import csot_bench  # noqa: F401
from csot_bench import labels

CASES = [("CSOT/MetaWorld-Scene-v0", "push-v3", "obj"), ("CSOT/MetaWorld-Scene-v0", "pick-place-v3", "obj"),
         ("CSOT/Fetch-Scene-v0", "push", "object0"), ("CSOT/Fetch-Scene-v0", "pick-and-place", "object0")]


def _project(obs, cam, point):
    world_from_cam = obs[f"{cam}_extrinsics"].astype(np.float64)
    p = np.linalg.inv(world_from_cam) @ np.append(point, 1.0)
    uvw = obs[f"{cam}_intrinsics"].astype(np.float64) @ p[:3]
    return int(round(uvw[1] / uvw[2])), int(round(uvw[0] / uvw[2])), p[2]


@pytest.mark.parametrize("env_id, task, body", CASES)
def test_target_label_covers_its_projection(env_id, task, body):
    env = gym.make(env_id, split="test", level=1, task=task, obs_mode="rgbd").unwrapped
    hits, distractor_hits = 0, 0
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        m, d = env.native.model, env.native.data
        mask = obs["agentview_mask"]
        assert set(np.unique(mask)) <= set(labels.MASK_LABELS)
        assert (mask == labels.ARM).any() and (mask == labels.HAND).any()
        r, c, depth = _project(obs, "agentview", d.xpos[m.body(body).id])
        assert depth > 0 and 0 <= r < mask.shape[0] and 0 <= c < mask.shape[1]
        hits += (mask[max(r - 1, 0) : r + 2, max(c - 1, 0) : c + 2] == labels.TARGET).any()
        for k, _ in enumerate(env.episode.scene.distractors):
            r, c, _ = _project(obs, "agentview", d.xpos[env.native.handles.slot_bodies[k]])
            distractor_hits += (mask[max(r - 1, 0) : r + 2, max(c - 1, 0) : c + 2] == labels.DISTRACTOR).any()
        # the mask follows depth: target pixels are where the target geoms are nearest
        assert (obs["agentview_depth"][mask == labels.TARGET] > 0).all()
    assert hits == 4
    assert distractor_hits >= 1
    env.close()


def test_goal_marker_is_reference_and_reach_goal_is_target():
    env = gym.make("CSOT/Fetch-Scene-v0", split="train", task="push").unwrapped
    obs, _ = env.reset(seed=2)
    assert (obs["agentview_mask"] == labels.REFERENCE).any()
    reach = gym.make("CSOT/Fetch-Scene-v0", split="train", task="reach").unwrapped
    obs, _ = reach.reset(seed=2)
    assert (obs["agentview_mask"] == labels.TARGET).any() and not (obs["agentview_mask"] == labels.REFERENCE).any()
    env.close(), reach.close()
