"""The SB3 agents: their env passes SB3's `check_env` on the state mode; each trains two steps, round-trips
through save/load with identical actions, acts with (7,) actions in [-1, 1], and is marked privileged."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3.common.env_checker import check_env

from tests.baselines.conftest import RL_AGENTS
from trirelvla_agent.eval_agent import load_agent
from trirelvla_agent.policies.factory import get_policy_class, make_policy_config
from trirelvla_agent.rl.env import DenseReward, make_state_env, state_spaces
from trirelvla_agent.train.online import main as rl_train

TWO_STEPS = {
    "sb3-sac": {"total_timesteps": 2, "learning_starts": 1, "batch_size": 1, "buffer_size": 100, "net_arch": (32, 32)},
    "sb3-ppo": {"total_timesteps": 2, "n_steps": 2, "batch_size": 2, "n_epochs": 1, "net_arch": (32, 32)},
}


@pytest.fixture(scope="module")
def states() -> np.ndarray:
    env = make_state_env("lift", reward="sparse")
    obs = [env.reset(seed=s)[0] for s in range(3)]
    obs += [env.step(env.action_space.sample())[0] for _ in range(2)]
    env.close()
    return np.stack(obs)


@pytest.mark.parametrize("reward", ["dense", "sparse"])
def test_state_env_passes_sb3_check_env(reward):
    env = make_state_env("reach", reward=reward)
    assert isinstance(env, DenseReward) == (reward == "dense")
    check_env(env, warn=False)
    obs_space, act_space = state_spaces()
    assert env.observation_space.shape == obs_space.shape and env.action_space == act_space
    env.close()


def test_dense_reward_is_minus_distance_plus_bonus():
    env = make_state_env("reach", reward="dense")
    obs, _ = env.reset(seed=0)
    obs, r, _, _, info = env.step(np.zeros(7, np.float32))
    expect = 10.0 * info["success"] - np.linalg.norm(obs[0:3] - obs[15:18])
    assert r == pytest.approx(expect) and r < 0
    env.close()


@pytest.mark.parametrize("name", RL_AGENTS)
def test_train_two_steps_save_load_act(name, tmp_path, states):
    policy_cls = get_policy_class(name)
    policy = policy_cls(make_policy_config(name, task="lift", **TWO_STEPS[name]))
    assert policy.privileged and policy.obs_mode == "state"
    before = [p.detach().clone() for p in policy.parameters()]
    policy.learn()
    assert policy.model.num_timesteps >= 2
    after = list(policy.parameters())
    assert len(before) == len(after) and any(not torch.equal(a, b) for a, b in zip(after, before)), "no update"
    policy.save_pretrained(tmp_path / "ckpt")
    loaded = policy_cls.from_pretrained(tmp_path / "ckpt")
    a = np.stack([policy.select_action(s) for s in states])
    b = np.stack([loaded.select_action(s) for s in states])
    np.testing.assert_array_equal(a, b)
    assert a.shape == (len(states), 7) and a.dtype == np.float32 and np.abs(a).max() <= 1.0


@pytest.mark.parametrize("name", RL_AGENTS)
def test_config_validation(name):
    with pytest.raises(ValueError, match="juggle"):
        make_policy_config(name, task="juggle")
    with pytest.raises(ValueError, match="reward='shaped'"):
        make_policy_config(name, reward="shaped")


@pytest.mark.parametrize("name", RL_AGENTS)
def test_rl_train_cli_then_eval_factory(name, tmp_path, states):
    sets = [f"{k}={list(v) if isinstance(v, tuple) else v}".replace(" ", "") for k, v in TWO_STEPS[name].items()]
    out = tmp_path / "run"
    assert rl_train(["--agent", name, "--task", "lift", "--output-dir", str(out), "--set", *sets]) == 0
    agent = load_agent(name, str(out))  # the run folder resolves to train/final
    assert (agent.name, agent.privileged, agent.obs_mode, agent.requires_checkpoint) == (name, True, "state", True)
    agent.reset()
    act = agent.act(states[0])
    assert act.shape == (7,) and act.dtype == np.float32 and np.abs(act).max() <= 1.0
    assert agent.describe()["privileged"] is True


def test_rl_train_refuses_an_imitation_agent(tmp_path, capsys):
    assert rl_train(["--agent", "openvla", "--output-dir", str(tmp_path)]) == 2
    assert "csot-train" in capsys.readouterr().err


def test_csot_train_trains_rl_agents_online(tmp_path):
    """`csot-train --agent sb3-ppo --task T` runs the agent's own online trainer (no demo file needed)."""
    from trirelvla_agent.train.cli import main as csot_train

    out = tmp_path / "ppo"
    assert csot_train(["--agent", "sb3-ppo", "--task", "reach", "--steps", "128", "--output-dir", str(out)]) == 0
    agent = load_agent("sb3-ppo", str(out))
    assert agent.privileged and agent.obs_mode == "state"
