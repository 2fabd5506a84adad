"""Observation spaces of the suite envs and the privileged `state` vector."""

from __future__ import annotations

import string

import numpy as np
from gymnasium import spaces

from csot_bench import labels
from csot_bench.sim.state import SimView
from csot_bench.tasks import TASKS

INSTRUCTION_CHARSET = string.ascii_lowercase + string.digits + " -,.'"
INSTRUCTION_MAX_LENGTH = 200
STATE_RELATIONS = (None, "on", "inside", "left of", "right of", "in front of", "behind")
STATE_DIM = labels.PROPRIO_DIM + 2 * 7 + len(TASKS) + len(STATE_RELATIONS)
"""Privileged state: proprio (15), target pose (pos 3 + quat 4), reference pose (7, zeros if none), task one-hot,
relation one-hot."""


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
    entries["instruction"] = spaces.Text(max_length=INSTRUCTION_MAX_LENGTH, min_length=1, charset=INSTRUCTION_CHARSET)
    return spaces.Dict(entries)


def state_vector(view: SimView, task: str, relation: str | None, has_reference: bool) -> np.ndarray:
    poses = [np.concatenate([view.pos(0), view.quat(0)])]
    poses.append(np.concatenate([view.pos(1), view.quat(1)]) if has_reference else np.zeros(7))
    task_hot = np.zeros(len(TASKS))
    task_hot[list(TASKS).index(task)] = 1.0
    rel_hot = np.zeros(len(STATE_RELATIONS))
    rel_hot[STATE_RELATIONS.index(relation)] = 1.0
    return np.concatenate([view.proprio(), *poses, task_hot, rel_hot]).astype(np.float32)
