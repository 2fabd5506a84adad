"""`get_state()`/`set_state()` of the external scene envs continue a trajectory bit for bit, truncation included."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import csot_bench  # noqa: F401  (registers the env ids)

ONE_TASK = {"CSOT/MetaWorld-Scene-v0": "push-v3", "CSOT/Fetch-Scene-v0": "push"}


def _equal(x, y) -> bool:
    if isinstance(x, dict):
        return x.keys() == y.keys() and all(_equal(x[k], y[k]) for k in x)
    return np.array_equal(x, y)


@pytest.mark.parametrize("obs_mode", ["state", "rgb"])
@pytest.mark.parametrize("env_id", sorted(ONE_TASK))
def test_set_state_continues_bit_for_bit(env_id, obs_mode):
    kwargs = dict(split="test", obs_mode=obs_mode, image_size=32, task=ONE_TASK[env_id])
    a, b = gym.make(env_id, **kwargs).unwrapped, gym.make(env_id, **kwargs).unwrapped
    a.reset(seed=5)
    limit = a.episode.max_steps
    start = limit - 10 if obs_mode == "state" else 10  # rgb: a mid-episode stretch (rendering is slow)
    actions = np.random.default_rng(0).uniform(-1, 1, (limit + 10, a.action_dim))
    for t in range(start):
        assert not any(a.step(0.2 * actions[t])[2:4]), "the warm-up must not end the episode"
    state = a.get_state()
    b.reset(options={"episode": a.episode.to_dict()})
    b.set_state(state)
    assert np.array_equal(b.get_state(), state)
    for t in range(start, start + (20 if obs_mode == "state" else 5)):
        ra, rb = a.step(actions[t]), b.step(actions[t])
        assert _equal(ra[0], rb[0]), f"observations differ {t + 1 - start} steps after set_state"
        assert ra[1:4] == rb[1:4] and ra[4]["step"] == rb[4]["step"]
        assert np.array_equal(a.get_state(), b.get_state())
        if ra[2] or ra[3]:
            break
    if obs_mode == "state":
        assert ra[3] and ra[4]["step"] == limit, "both copies truncate at the episode's step limit"
    a.close(), b.close()
