"""Observation spaces of the suite envs and the privileged `state` vector."""

from __future__ import annotations

import multiprocessing
import string
from collections.abc import Sequence
from ctypes import c_int32

import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import shared_memory as vector_shared_memory

from csot_bench import labels
from csot_bench.sim.state import SimView
from csot_bench.tasks import TASKS

INSTRUCTION_CHARSET = string.ascii_lowercase + string.digits + " -,.'"
INSTRUCTION_MAX_LENGTH = 200
STATE_RELATIONS = (None, "on", "inside", "left of", "right of", "in front of", "behind")
STATE_DIM = labels.PROPRIO_DIM + 2 * 7 + len(TASKS) + len(STATE_RELATIONS)
"""Privileged state: proprio (15), target pose (pos 3 + quat 4), reference pose (7, zeros if none), task one-hot,
relation one-hot."""


class InstructionText(spaces.Text):
    """The `instruction` entry: a gymnasium `Text` space that also travels through a vector env's shared memory.

    gymnasium's `AsyncVectorEnv(shared_memory=True)` (the default, also behind `gym.make_vec(...,
    vectorization_mode="async")`) reads a `Text` entry out of the shared buffer once, when the vector env is
    built, so every later reset and step returns that first read: the all-zero buffer decoded, `"aaa..."`. The
    reader registered below returns a live view instead, decoded from the buffer on each access; the vector
    env's default `copy=True` turns it into a plain tuple of strings on every reset and step. Writing a string
    that is not in the space (too long, a character outside the charset) raises a ValueError that says so.
    """


class SharedTexts(Sequence):
    """The strings of `n` envs in a shared buffer of character indices, decoded on access (a copy, deep or
    pickled, is a plain tuple)."""

    def __init__(self, space: spaces.Text, buffer, n: int):
        self._space, self._buffer, self._n = space, buffer, n

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, index):
        if isinstance(index, slice):
            return tuple(self)[index]
        size = self._space.max_length
        row = np.frombuffer(self._buffer.get_obj(), dtype=np.int32)[range(self._n)[index] * size :][:size]
        chars, n_chars = self._space.character_list, len(self._space.character_set)
        return "".join(chars[i] for i in row if i < n_chars)

    def __eq__(self, other) -> bool:
        return isinstance(other, (tuple, list, SharedTexts)) and tuple(self) == tuple(other)

    def __repr__(self) -> str:
        return repr(tuple(self))

    def __deepcopy__(self, memo) -> tuple[str, ...]:
        return tuple(self)

    def __reduce__(self):
        return tuple, (tuple(self),)


@vector_shared_memory.read_from_shared_memory.register(InstructionText)
def _read_instruction(space: InstructionText, shared_memory, n: int = 1) -> SharedTexts:
    return SharedTexts(space, shared_memory, n)


@vector_shared_memory.write_to_shared_memory.register(InstructionText)
def _write_instruction(space: InstructionText, index: int, value: str, shared_memory) -> None:
    if not space.contains(value):
        bad = sorted({c for c in str(value) if c not in space.character_set})
        raise ValueError(
            f"instruction {value!r} does not fit {space}: length {len(str(value))} (at most {space.max_length}), "
            f"characters outside the charset {bad}"
        )
    size = space.max_length
    row = np.full(size, len(space.character_set), dtype=np.int32)
    row[: len(value)] = [space.character_index(c) for c in value]
    np.frombuffer(shared_memory.get_obj(), dtype=np.int32)[index * size : (index + 1) * size] = row


@vector_shared_memory.create_shared_memory.register(InstructionText)
def _create_instruction_memory(space: InstructionText, n: int = 1, ctx=None):
    return (ctx or multiprocessing).Array(c_int32, n * space.max_length)


def observation_space(
    obs_mode: str,
    cameras: tuple[str, ...],
    size: int,
    proprio_dim: int = labels.PROPRIO_DIM,
    state_dim: int = STATE_DIM,
) -> spaces.Space:
    """The observation space of an env in `obs_mode` rendering `cameras` at `size` px (defaults: the core suites')."""
    if obs_mode == "state":
        return spaces.Box(-np.inf, np.inf, (state_dim,), np.float32)
    entries: dict[str, spaces.Space] = {}
    for cam in cameras:
        entries[f"{cam}_rgb"] = spaces.Box(0, 255, (size, size, 3), np.uint8)
        entries[f"{cam}_mask"] = spaces.Box(0, max(labels.MASK_LABELS), (size, size), np.uint8)
        if obs_mode == "rgbd":
            entries[f"{cam}_depth"] = spaces.Box(0.0, np.inf, (size, size), np.float32)
            entries[f"{cam}_intrinsics"] = spaces.Box(-np.inf, np.inf, (3, 3), np.float32)
            entries[f"{cam}_extrinsics"] = spaces.Box(-np.inf, np.inf, (4, 4), np.float32)
    entries["proprio"] = spaces.Box(-np.inf, np.inf, (proprio_dim,), np.float32)
    entries["instruction"] = InstructionText(
        max_length=INSTRUCTION_MAX_LENGTH, min_length=1, charset=INSTRUCTION_CHARSET
    )
    return spaces.Dict(entries)


def state_vector(view: SimView, task: str, relation: str | None, has_reference: bool) -> np.ndarray:
    poses = [np.concatenate([view.pos(0), view.quat(0)])]
    poses.append(np.concatenate([view.pos(1), view.quat(1)]) if has_reference else np.zeros(7))
    task_hot = np.zeros(len(TASKS))
    task_hot[list(TASKS).index(task)] = 1.0
    rel_hot = np.zeros(len(STATE_RELATIONS))
    rel_hot[STATE_RELATIONS.index(relation)] = 1.0
    return np.concatenate([view.proprio(), *poses, task_hot, rel_hot]).astype(np.float32)
