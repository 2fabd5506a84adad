"""DropInstruction and EncodeInstruction: the string becomes fixed-length token ids that decode back to it (or
goes away), observations stay in the declared spaces, check_env passes, and vector envs batch the ids."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import csot_bench  # noqa: F401
from csot_bench.envs.spaces import INSTRUCTION_CHARSET, INSTRUCTION_MAX_LENGTH
from csot_bench.wrappers import DropInstruction, DropMasks, EncodeInstruction, decode_instruction, encode_instruction
from csot_bench.wrappers.instruction import PAD_ID, UNK_ID, VOCAB_SIZE


def _make(env_id="CSOT/Task-v0", **kw):
    return gym.make(env_id, image_size=16, cameras=["wrist"], **kw)


def test_tokenizer_round_trips_and_pads():
    text = "put the " + INSTRUCTION_CHARSET + " on it"
    ids = encode_instruction(text)
    assert ids.shape == (INSTRUCTION_MAX_LENGTH,) and ids.dtype == np.int64
    assert decode_instruction(ids) == text
    assert (ids[len(text) :] == PAD_ID).all() and (ids[: len(text)] != PAD_ID).all()
    assert ids.min() >= 0 and ids.max() < VOCAB_SIZE
    assert len(set(encode_instruction(INSTRUCTION_CHARSET).tolist()) - {PAD_ID}) == len(INSTRUCTION_CHARSET)
    assert encode_instruction("lift the cube", 16).tolist() == [12, 9, 6, 20, 37, 20, 8, 5, 37, 3, 21, 2, 5, 0, 0, 0]
    unknown = encode_instruction("do: X", 8)
    assert unknown[2] == UNK_ID and unknown[4] == UNK_ID and decode_instruction(unknown) == "do? ?"
    with pytest.raises(ValueError, match="max_length=4"):
        encode_instruction("too long", 4)


def test_encoded_ids_decode_back_to_the_instruction():
    env = EncodeInstruction(DropMasks(_make(split="test", level=3)))
    space = env.observation_space["instruction"]
    assert space == gym.spaces.Box(0, VOCAB_SIZE - 1, (INSTRUCTION_MAX_LENGTH,), np.int64)
    seen = set()
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        assert env.observation_space.contains(obs)
        assert decode_instruction(obs["instruction"]) == info["instruction"] == env.unwrapped.episode.instruction
        seen.add(info["instruction"])
        obs, _, _, _, info = env.step(np.zeros(7, np.float32))
        assert env.observation_space.contains(obs) and decode_instruction(obs["instruction"]) == info["instruction"]
    assert len(seen) > 1
    env.close()


def test_shorter_max_length_and_bad_values():
    env = EncodeInstruction(_make(), max_length=120)
    obs, info = env.reset(seed=0)
    assert obs["instruction"].shape == (120,) and decode_instruction(obs["instruction"]) == info["instruction"]
    with pytest.raises(ValueError, match="max_length"):
        EncodeInstruction(_make(), max_length=0)
    for wrapper in (EncodeInstruction, DropInstruction):
        with pytest.raises(ValueError, match="'instruction' entry"):
            wrapper(_make(obs_mode="state"))
    env.close()


def test_drop_instruction_removes_the_text_entry():
    env = DropInstruction(_make())
    assert "instruction" not in env.observation_space.spaces
    assert not any(isinstance(s, gym.spaces.Text) for s in env.observation_space.spaces.values())
    obs, _ = env.reset(seed=2)
    assert "instruction" not in obs and "wrist_rgb" in obs and env.observation_space.contains(obs)
    env.close()


@pytest.mark.parametrize("wrap", [EncodeInstruction, DropInstruction])
def test_check_env_passes_on_the_wrapped_env(wrap):
    env = wrap(DropMasks(_make("CSOT/Compound-v0", split="test")))
    check_env(env, skip_render_check=True)
    env.close()


def test_vector_envs_batch_the_token_ids():
    def make():
        return EncodeInstruction(DropMasks(_make()))

    envs = gym.vector.SyncVectorEnv([make, make])
    obs, info = envs.reset(seed=[0, 1])
    assert obs["instruction"].shape == (2, INSTRUCTION_MAX_LENGTH) and obs["instruction"].dtype == np.int64
    assert [decode_instruction(ids) for ids in obs["instruction"]] == list(info["instruction"])
    envs.close()
    # shared memory between processes (spawn, not fork: a forked child can hang in Mesa's EGL)
    envs = gym.vector.AsyncVectorEnv([make], shared_memory=True, context="spawn")
    obs, info = envs.reset(seed=[3])
    assert decode_instruction(obs["instruction"][0]) == info["instruction"][0]
    obs, *_ = envs.step(np.zeros((1, 7), np.float32))
    assert envs.single_observation_space.contains({k: v[0] for k, v in obs.items()})
    envs.close()
