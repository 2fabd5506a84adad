"""The envs under outside clients: gymnasium's vector envs (shared memory, fork, autoreset) and stepping after the
episode ended."""

import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector.utils import create_shared_memory, read_from_shared_memory, write_to_shared_memory

import csot_bench  # noqa: F401
from csot_bench.envs.base import ResetNeeded
from csot_bench.envs.spaces import InstructionText

KW = dict(image_size=16, cameras=["agentview"])


def _make_scene():  # module-level, so a spawned worker re-imports this module (and with it csot_bench)
    return gym.make("CSOT/Scene-v0", **KW)


def _single_instructions(seeds):
    env = _make_scene()
    out = tuple(env.reset(seed=s)[0]["instruction"] for s in seeds)
    env.close()
    return out


def _check_instructions(envs):
    expected = _single_instructions([0, 1])
    assert len(set(expected)) == 2 and all(len(e) > 5 for e in expected)
    obs, info = envs.reset(seed=0)
    assert tuple(obs["instruction"]) == expected
    assert tuple(info["instruction"]) == expected
    obs, *_ = envs.step(np.zeros((2, 7), np.float32))
    assert tuple(obs["instruction"]) == expected
    assert all(isinstance(s, str) for s in obs["instruction"])
    envs.close()


def test_make_vec_async_defaults_carry_the_instruction():
    """Shared memory on (the default): the strings of every reset and step, not the empty buffer's 'aaa...'."""
    envs = gym.make_vec(
        "CSOT/Scene-v0", num_envs=2, vectorization_mode="async", vector_kwargs={"context": "spawn"}, **KW
    )
    _check_instructions(envs)


def test_async_vector_env_defaults_carry_the_instruction():
    _check_instructions(gym.vector.AsyncVectorEnv([_make_scene, _make_scene], context="spawn"))


def test_sync_vector_env_carries_the_instruction():
    _check_instructions(gym.make_vec("CSOT/Scene-v0", num_envs=2, vectorization_mode="sync", **KW))


def test_shared_text_buffer_round_trip():
    """The buffer holds the latest write of every env (read once, decoded on access); a copy is a plain tuple."""
    import copy
    import pickle

    space = _make_scene().observation_space["instruction"]
    assert isinstance(space, InstructionText)
    buffer = create_shared_memory(space, n=2)
    view = read_from_shared_memory(space, buffer, n=2)
    write_to_shared_memory(space, 0, "pick up the can", buffer)
    write_to_shared_memory(space, 1, "x" * space.max_length, buffer)
    assert view == ("pick up the can", "x" * space.max_length)
    write_to_shared_memory(space, 0, "a", buffer)
    assert view[0] == "a" and view[-1] == "x" * space.max_length and list(view[:1]) == ["a"]
    assert copy.deepcopy(view) == ("a", "x" * space.max_length) and type(copy.deepcopy(view)) is tuple
    assert type(pickle.loads(pickle.dumps(view))) is tuple
    with pytest.raises(ValueError, match=r"characters outside the charset \['!', 'P'\]"):
        write_to_shared_memory(space, 0, "Pick!", buffer)
    with pytest.raises(ValueError, match="at most 200"):
        write_to_shared_memory(space, 0, "a" * 201, buffer)


_FORK_AFTER_RENDER = textwrap.dedent(
    """
    import gymnasium as gym
    import csot_bench
    env = gym.make("CSOT/Scene-v0", image_size=16, cameras=["agentview"])
    env.reset(seed=0)  # the parent renders: EGL is initialised
    env.close()
    envs = gym.make_vec("CSOT/Scene-v0", num_envs=2, vectorization_mode="async", image_size=16,
                        cameras=["agentview"])  # default context: fork
    try:
        envs.reset(seed=0)
    except RuntimeError as exc:
        print("RAISED:", exc)
    else:
        print("NO ERROR")
    envs.close()
    """
)


@pytest.mark.skipif(not hasattr(__import__("os"), "register_at_fork"), reason="needs fork")
def test_fork_after_render_raises_instead_of_hanging():
    """A forked worker of a parent that rendered would hang in Mesa's EGL; it raises, and the vector env hands the
    error to the caller, naming the spawn context."""
    result = subprocess.run([sys.executable, "-c", _FORK_AFTER_RENDER], capture_output=True, text=True, timeout=180)
    assert "RAISED:" in result.stdout, result.stdout + result.stderr
    assert 'vector_kwargs={"context": "spawn"}' in result.stdout
    assert 'AsyncVectorEnv(env_fns, context="spawn")' in result.stdout


class _AlwaysSucceeds:
    def __init__(self, task):
        self.task = task

    def __getattr__(self, name):
        return getattr(self.task, name)

    def success(self, *args, **kwargs):
        return True


def test_step_after_termination_raises_until_reset():
    env = _make_scene()
    env.reset(seed=0)
    env.unwrapped._task = _AlwaysSucceeds(env.unwrapped._task)
    _, reward, terminated, truncated, info = env.step(np.zeros(7, np.float32))
    assert terminated and not truncated and reward == 1.0 and info["success"]
    with pytest.raises(ResetNeeded, match=r"episode ended .* call reset\(\)"):
        env.step(np.zeros(7, np.float32))
    assert isinstance(ResetNeeded("x"), RuntimeError)
    env.reset(seed=0)
    _, _, terminated, _, _ = env.step(np.zeros(7, np.float32))  # the real task again
    assert not terminated
    env.close()


def test_step_after_truncation_raises_until_reset():
    env = _make_scene()
    _, info = env.reset(seed=0)
    spec = {**__import__("json").loads(info["episode_spec"]), "max_steps": 2}
    env.reset(options={"episode": spec})
    assert not any(env.step(np.zeros(7, np.float32))[2:4])
    _, _, terminated, truncated, _ = env.step(np.zeros(7, np.float32))
    assert truncated and not terminated
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(7, np.float32))
    env.close()


def test_an_ended_episode_pickles_as_ended():
    import pickle

    env = _make_scene()
    env.reset(seed=0)
    env.unwrapped._task = _AlwaysSucceeds(env.unwrapped._task)
    env.step(np.zeros(7, np.float32))
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    with pytest.raises(ResetNeeded):
        clone.step(np.zeros(7, np.float32))
    env.close(), clone.close()


def test_vector_autoreset_resets_an_ended_env_instead_of_stepping_it():
    """Next-step autoreset: the step after an env's termination resets it (no ResetNeeded), the others step on."""
    envs = gym.vector.SyncVectorEnv([_make_scene, _make_scene])
    envs.reset(seed=0)
    first = envs.envs[0].unwrapped
    first._task = _AlwaysSucceeds(first._task)
    _, _, terminated, _, _ = envs.step(np.zeros((2, 7), np.float32))
    assert terminated.tolist() == [True, False]
    _, _, terminated, truncated, info = envs.step(np.zeros((2, 7), np.float32))
    assert info["step"].tolist() == [0, 2] and not terminated.any() and not truncated.any()
    _, _, terminated, _, info = envs.step(np.zeros((2, 7), np.float32))  # the reset env has its real task back
    assert info["step"].tolist() == [1, 3] and not terminated.any()
    envs.close()
