"""Stable-Baselines3 on an image env: `CSOT/Scene-v0` in rgb passes SB3's check_env once the masks and the
instruction string are dropped or encoded, and a `MultiInputPolicy` builds, trains a few steps and acts on it."""

import warnings

import gymnasium as gym
import numpy as np
import pytest

import csot_bench  # noqa: F401
from csot_bench.wrappers import DropInstruction, DropMasks, EncodeInstruction

sb3 = pytest.importorskip("stable_baselines3")
from stable_baselines3.common.env_checker import check_env  # noqa: E402


def _scene(**kw):
    return gym.make("CSOT/Scene-v0", image_size=64, obs_mode="rgb", **kw)


@pytest.mark.parametrize("instruction", [EncodeInstruction, DropInstruction])
def test_sb3_check_env_passes_without_warnings(instruction):
    env = instruction(DropMasks(_scene()))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, warn=True)
    sb3_warnings = [str(w.message) for w in caught if "stable_baselines3" in w.filename]
    assert sb3_warnings == []
    env.close()


def test_the_masks_alone_draw_sb3_warnings():
    """Control: the masks are 2-D boxes, which SB3 warns are neither images nor vectors."""
    env = EncodeInstruction(_scene())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, warn=True)
    assert any("_mask" in str(w.message) and "unconventional shape" in str(w.message) for w in caught)
    env.close()


def test_multi_input_policy_trains_and_acts():
    env = EncodeInstruction(DropMasks(_scene(cameras=["agentview"])))
    model = sb3.PPO("MultiInputPolicy", env, n_steps=4, batch_size=4, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=4)
    assert model.num_timesteps >= 4
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (7,) and np.abs(action).max() <= 1.0
    env.close()


def test_the_text_space_is_what_sb3_refuses():
    """Control: SB3's buffers have no shape for the `Text` entry; the token ids have a fixed one."""
    from stable_baselines3.common.preprocessing import get_obs_shape

    env = DropMasks(_scene(cameras=["agentview"]))
    with pytest.raises(NotImplementedError, match="Text"):
        get_obs_shape(env.observation_space)
    shapes = get_obs_shape(EncodeInstruction(env).observation_space)
    assert shapes == {"agentview_rgb": (64, 64, 3), "instruction": (200,), "proprio": (15,)}
    env.close()


def _readme_sb3_recipe() -> str:
    from pathlib import Path

    readme = (Path(__file__).parents[2] / "README.md").read_text()
    wrappers = readme.split("\n## Wrappers\n", 1)[1].split("\n## ", 1)[0]
    blocks = [b.split("```", 1)[0] for b in wrappers.split("```python\n")[1:]]
    (recipe,) = [b for b in blocks if "MultiInputPolicy" in b]
    return recipe


def test_the_readme_ppo_recipe_learns():
    """The README's recipe as written (only shortened): PPO's MultiInputPolicy on the rgb Scene env, with both
    default cameras, collects rollouts and takes gradient steps."""
    import torch

    recipe = _readme_sb3_recipe()
    assert "EncodeInstruction(DropMasks(" in recipe and '"CSOT/Scene-v0", obs_mode="rgb"' in recipe
    for long, short in [
        ("n_steps=256, batch_size=64", "n_steps=8, batch_size=8, n_epochs=2, seed=0, device='cpu'"),
        ("total_timesteps=100_000", "total_timesteps=16"),
    ]:
        assert long in recipe
        recipe = recipe.replace(long, short)
    namespace: dict = {}
    torch.manual_seed(0)
    exec(
        compile(
            recipe.replace(
                "model.learn(", "before = [p.detach().clone() for p in model.policy.parameters()]\nmodel.learn("
            ),
            "README",
            "exec",
        ),
        namespace,
    )
    model, env = namespace["model"], namespace["env"]
    assert model.num_timesteps == 16
    assert set(env.observation_space.spaces) == {"agentview_rgb", "wrist_rgb", "proprio", "instruction"}
    changed = [not torch.equal(b, p) for b, p in zip(namespace["before"], model.policy.parameters())]
    assert any(changed)  # the updates moved the weights
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (7,)
    env.close()


def test_small_images_fail_in_sb3s_cnn():
    """Control for the README's note: below 36 px SB3's NatureCNN has no room for its kernels."""
    env = EncodeInstruction(DropMasks(gym.make("CSOT/Scene-v0", image_size=32, obs_mode="rgb", cameras=["agentview"])))
    with pytest.raises(RuntimeError, match="Kernel size can't be greater than actual input size"):
        sb3.PPO("MultiInputPolicy", env, n_steps=4, batch_size=4, device="cpu")
    env.close()
