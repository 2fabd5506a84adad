"""DropMasks: every `<cam>_mask` key leaves the observation and its space, the rest is the env's own, the
wrapped env passes gymnasium's check_env, and csot-eval withholds masks by the same rule."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import csot_bench  # noqa: F401
from csot_bench.eval.worker import agent_view
from csot_bench.wrappers import DropMasks, is_mask_key, without_masks

CAMERAS = ["agentview", "wrist", "sideview"]


def _make(obs_mode="rgb", env_id="CSOT/Scene-v0", **kw):
    return gym.make(env_id, image_size=32, cameras=CAMERAS, obs_mode=obs_mode, **kw)


@pytest.mark.parametrize("obs_mode", ["rgb", "rgbd"])
def test_masks_are_gone_and_the_rest_is_unchanged(obs_mode):
    plain, wrapped = _make(obs_mode), DropMasks(_make(obs_mode))
    keys = set(wrapped.observation_space.spaces)
    assert keys == {k for k in plain.observation_space.spaces if not k.endswith("_mask")}
    assert not any(k.endswith("_mask") for k in keys) and {f"{c}_rgb" for c in CAMERAS} <= keys
    for k in keys:
        assert wrapped.observation_space[k] == plain.observation_space[k]
    rng = np.random.default_rng(0)
    steps = [(plain.reset(seed=4), wrapped.reset(seed=4))]
    for _ in range(3):
        action = rng.uniform(-1, 1, 7).astype(np.float32)
        steps.append((plain.step(action), wrapped.step(action)))
    for p, w in steps:
        obs_p, obs_w = p[0], w[0]
        assert {f"{c}_mask" for c in CAMERAS} <= set(obs_p)  # the env itself still renders them
        assert set(obs_w) == keys and not any(k.endswith("_mask") for k in obs_w)
        assert wrapped.observation_space.contains(obs_w)
        assert data_equivalence({k: v for k, v in obs_p.items() if k in keys}, obs_w, exact=True)
        assert data_equivalence(p[1:], w[1:], exact=True)  # reward, flags and info untouched
    plain.close(), wrapped.close()


def test_check_env_passes_on_the_wrapped_env():
    env = DropMasks(_make("rgbd", "CSOT/Object-v0", split="test"))
    check_env(env, skip_render_check=True)
    env.close()


def test_state_mode_is_refused():
    with pytest.raises(ValueError, match="Dict observation space"):
        DropMasks(_make("state"))


def test_eval_withholds_masks_by_the_same_rule():
    env = _make("rgb")
    obs, _ = env.reset(seed=1)
    seen = agent_view(obs, privileged=False, obs_mode="rgb")
    assert set(seen) == set(without_masks(obs)) == {k for k in obs if not is_mask_key(k)}
    assert data_equivalence(seen, DropMasks(env).observation(obs), exact=True)
    assert agent_view(obs, privileged=True, obs_mode="rgb") is obs  # privileged agents see everything
    assert is_mask_key("wrist_mask") and not is_mask_key("wrist_rgb") and not is_mask_key("proprio")
    env.close()


def test_external_scene_masks_are_dropped():
    pytest.importorskip("gymnasium_robotics", reason="the external suites need the optional extra `external`")
    env = DropMasks(gym.make("CSOT/Fetch-Scene-v0", image_size=32, task="push"))
    assert set(env.observation_space.spaces) == {"agentview_rgb", "wrist_rgb", "proprio", "instruction"}
    obs, _ = env.reset(seed=0)
    assert set(obs) == set(env.observation_space.spaces) and env.observation_space.contains(obs)
    obs, *_ = env.step(np.zeros(4, np.float32))
    assert env.observation_space.contains(obs)
    env.close()
