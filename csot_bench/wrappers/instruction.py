"""DropInstruction and EncodeInstruction: make the `instruction` string of a CSOT observation array-shaped.

The instruction is a `gymnasium.spaces.Text` entry. Learners built for arrays only, such as Stable-Baselines3's
`MultiInputPolicy`, refuse `Text` spaces, and vector envs batch a `Text` entry as a tuple of strings rather than
an array. Either wrapper turns the observation into a `Dict` of arrays only:

- `DropInstruction` removes the entry (for single-task training, where the instruction is constant).
- `EncodeInstruction` replaces it by a fixed-length `Box` of int64 token ids from a character-level tokenizer.

The tokenizer is deterministic and needs no download. Its vocabulary is the instruction character set of the
CSOT envs (`csot_bench.envs.spaces.INSTRUCTION_CHARSET`: lower-case letters, digits and ``" -,.'"``):

| id                  | meaning                                                   |
|---------------------|-----------------------------------------------------------|
| 0 (`PAD_ID`)        | padding after the end of the instruction                  |
| 1 .. len(CHARSET)   | `CHARSET[id - 1]`                                         |
| `UNK_ID`            | any character outside `CHARSET` (decodes as `"?"`)        |

`encode_instruction("lift the cube", 16)` is `[12, 9, 6, 20, 37, 20, 8, 5, 37, 3, 21, 2, 5, 0, 0, 0]`, and
`decode_instruction` maps the ids back to the string (exactly, for characters of `CHARSET`).

    env = EncodeInstruction(DropMasks(gym.make("CSOT/Scene-v0", image_size=64)))
    obs, _ = env.reset(seed=0)
    decode_instruction(obs["instruction"])   # the instruction in words
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from csot_bench.envs.spaces import INSTRUCTION_CHARSET, INSTRUCTION_MAX_LENGTH

CHARSET = INSTRUCTION_CHARSET
"""The tokenizer's characters, in id order (id = position + 1)."""
PAD_ID = 0
UNK_ID = len(CHARSET) + 1
VOCAB_SIZE = len(CHARSET) + 2
"""Number of distinct token ids (padding, the characters, unknown)."""
_IDS = {c: i + 1 for i, c in enumerate(CHARSET)}


def encode_instruction(text: str, max_length: int = INSTRUCTION_MAX_LENGTH) -> np.ndarray:
    """(max_length,) int64 token ids of `text`, padded with `PAD_ID`; ValueError if `text` is longer."""
    if len(text) > max_length:
        raise ValueError(f"instruction of {len(text)} characters does not fit max_length={max_length}: {text!r}")
    ids = np.full(max_length, PAD_ID, dtype=np.int64)
    ids[: len(text)] = [_IDS.get(c, UNK_ID) for c in text]
    return ids


def decode_instruction(ids: Any) -> str:
    """The string of token ids from `encode_instruction` (up to the first padding id)."""
    out = []
    for i in np.asarray(ids).tolist():
        if i == PAD_ID:
            break
        out.append(CHARSET[i - 1] if 1 <= i <= len(CHARSET) else "?")
    return "".join(out)


def _text_key(env: gym.Env, key: str, wrapper: str) -> spaces.Dict:
    space = env.observation_space
    if not isinstance(space, spaces.Dict) or key not in space.spaces:
        raise ValueError(f"{wrapper} needs a Dict observation space with a {key!r} entry, got {space}")
    return space


class DropInstruction(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Removes the `key` entry (default `"instruction"`) from the observation and from `observation_space`."""

    def __init__(self, env: gym.Env, key: str = "instruction") -> None:
        gym.utils.RecordConstructorArgs.__init__(self, key=key)
        gym.ObservationWrapper.__init__(self, env)
        space = _text_key(env, key, "DropInstruction")
        self.key = key
        self.observation_space = spaces.Dict({k: s for k, s in space.spaces.items() if k != key})

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in observation.items() if k != self.key}


class EncodeInstruction(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Replaces the `key` string (default `"instruction"`) by its token ids, a `Box(0, VOCAB_SIZE - 1,
    (max_length,), int64)` entry; see the module docstring for the tokenizer.

    `max_length` defaults to the `Text` space's own maximum length (200 for the CSOT envs), so every valid
    instruction fits.
    """

    def __init__(self, env: gym.Env, key: str = "instruction", max_length: int | None = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, key=key, max_length=max_length)
        gym.ObservationWrapper.__init__(self, env)
        space = _text_key(env, key, "EncodeInstruction")
        text = space.spaces[key]
        if max_length is None:
            max_length = text.max_length if isinstance(text, spaces.Text) else INSTRUCTION_MAX_LENGTH
        if not isinstance(max_length, int) or max_length < 1:
            raise ValueError(f"max_length must be a positive int, got {max_length!r}")
        self.key, self.max_length = key, max_length
        entries = dict(space.spaces)
        entries[key] = spaces.Box(0, VOCAB_SIZE - 1, (max_length,), np.int64)
        self.observation_space = spaces.Dict(entries)

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        obs = dict(observation)
        obs[self.key] = encode_instruction(obs[self.key], self.max_length)
        return obs
