"""DenseReward: reward = 10 * success - distance(end effector, target), the same in every observation mode;
observations, flags and info stay the env's own; the SB3 training env uses this wrapper."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import csot_bench  # noqa: F401
from csot_bench.wrappers import DenseReward


def _make(obs_mode="state", **kw):
    kw.setdefault("task", "reach")
    return gym.make("CSOT/Task-v0", obs_mode=obs_mode, image_size=16, cameras=["wrist"], **kw)


def _actions(n=6, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, 7).astype(np.float32) for _ in range(n)]


def test_reward_is_minus_distance_plus_bonus():
    env = DenseReward(_make())
    env.reset(seed=0)
    for action in _actions():
        obs, r, _, _, info = env.step(action)
        dist = float(np.linalg.norm(obs[0:3] - obs[15:18]))
        assert r == 10.0 * float(info["success"]) - dist and r < 0 and dist > 0
        assert env.distance(obs) == dist
    env.close()


class _Succeeds(gym.Env):
    """A stand-in whose every step succeeds, end effector at (0, 0, 0), target at (0.3, 0.4, 0)."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (43,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (7,), np.float32)
    view = None

    def __init__(self, info_success: bool = True):
        self.info_success = info_success

    def reset(self, *, seed=None, options=None):
        return np.zeros(43, np.float32), {}

    def step(self, action):
        obs = np.zeros(43, np.float32)
        obs[15:18] = (0.3, 0.4, 0.0)
        return obs, 1.0, True, False, {"success": True} if self.info_success else {}


@pytest.mark.parametrize("info_success", [True, False])
def test_success_earns_the_bonus(info_success):
    env = DenseReward(_Succeeds(info_success), success_bonus=3.0)
    env.reset()
    obs, r, terminated, _, _ = env.step(np.zeros(7, np.float32))
    dist = float(np.linalg.norm(np.float32([0.3, 0.4, 0.0])))
    assert env.distance(obs) == dist and r == 3.0 - dist and terminated  # without info["success"]: reward > 0


def test_only_the_reward_changes():
    plain, wrapped = _make(), DenseReward(_make())
    assert data_equivalence(plain.reset(seed=5), wrapped.reset(seed=5), exact=True)
    for action in _actions():
        p, w = plain.step(action), wrapped.step(action)
        assert data_equivalence((p[0], *p[2:]), (w[0], *w[2:]), exact=True)
        assert p[1] == 0.0 and w[1] != p[1]
    assert wrapped.observation_space == plain.observation_space and wrapped.action_space == plain.action_space
    plain.close(), wrapped.close()


def test_image_modes_give_the_state_mode_rewards():
    state, rgb = DenseReward(_make("state", task="lift")), DenseReward(_make("rgb", task="lift"))
    state.reset(seed=7), rgb.reset(seed=7)
    for action in _actions(seed=1):
        r_state, r_rgb = state.step(action)[1], rgb.step(action)[1]
        assert r_state == r_rgb  # bit for bit: the same float32 positions
    state.close(), rgb.close()


def test_check_env_passes_and_other_envs_are_refused():
    env = DenseReward(_make(split="test", level=1, task=None))
    check_env(env, skip_render_check=True)
    env.close()
    with pytest.raises(ValueError, match="core CSOT suite"):
        DenseReward(gym.make("CartPole-v1"))


def test_the_sb3_training_env_uses_this_wrapper():
    rl_env = pytest.importorskip("trirelvla_agent.rl.env")
    assert rl_env.DenseReward is DenseReward
    env = rl_env.make_state_env("reach", reward="dense")
    assert isinstance(env, DenseReward) and env.success_bonus == 10.0
    env.close()
