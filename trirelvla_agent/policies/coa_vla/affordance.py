"""Affordance targets of CoA-VLA, derived in the training data path only, from what every demo file holds:
`states` (the flat MuJoCo state: time first, then qpos with the robot's 9 joints and each object's free joint,
7 values, in the episode's object order; see `CSOTEnv.state_layout`), the `episode_spec` attribute (object roles,
task, relation) and `obs/proprio` (ee_pos first) and `actions` (gripper last).

Per frame t of a demo, world frame, metres (`AFFORDANCES` gives the sizes):
- object: the target object's position at t;
- grasp: the grasp point relative to the end effector (target position - ee position) and whether the gripper is
  closed at the end of the action chunk (1 / 0, from the demo's gripper command at t + chunk - 1);
- spatial: the goal region's centre: reach: the target; lift: the target's start position raised by LIFT_HEIGHT;
  on / inside (place, stack): the reference object; left of / right of / in front of / behind (place, push): the
  reference's position moved along the relation's direction by both footprint radii plus half the allowed gap,
  at the target's start height;
- movement: the unit direction of the end effector's displacement from t to t + chunk (the demo's last frame
  past its end).

A term that cannot be derived is masked in `aff_valid` (never zero-filled as if it were a target): the whole
object / grasp / spatial chain when the spec has no target or the state does not hold the objects where the spec
starts them (another layout), the spatial term for an unknown task or relation or a missing reference, the
movement term when the end effector does not move. The evaluation never reads any of this: it is computed here,
from the dataset's arrays, and reaches the policy only as `aff_*` keys of a training window.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

import numpy as np
from torch.utils.data import Dataset

from csot_bench.tasks.base import RELATION_DIRECTIONS, RELATION_GAP
from csot_bench.tasks.lift import LIFT_HEIGHT

logger = logging.getLogger(__name__)

AFFORDANCES: dict[str, int] = {"object": 3, "grasp": 4, "spatial": 3, "movement": 3}
"""Affordance name -> size, in the order of the chain."""
KEYS = tuple(f"aff_{name}" for name in AFFORDANCES)
VALID_KEY = "aff_valid"
ROBOT_QPOS = 9
"""qpos entries of the robot (7 arm joints, 2 fingers), before the objects' free joints."""
START_TOLERANCE = 0.01
"""Largest distance (m) between an object's state at frame 0 and its spec `xy` for the layout to be trusted."""
MIN_MOVE = 1e-3
"""End-effector displacement (m) below which the movement direction is undefined (masked)."""


def _footprint(obj: Mapping[str, Any]) -> float:
    from csot_bench.sim.shapes import footprint

    return footprint(str(obj["shape"]), tuple(obj["size"]), float(obj["scale"]))


def object_positions(spec: Mapping[str, Any], states: np.ndarray) -> np.ndarray | None:
    """(T, n_objects, 3) object positions from the flat states, or None if the layout does not fit the spec."""
    objects = spec.get("objects")
    if not isinstance(objects, list) or not objects:
        return None
    n = len(objects)
    start = 1 + ROBOT_QPOS  # after the time
    if states.ndim != 2 or states.shape[1] < start + 7 * n:
        return None
    pos = np.stack([states[:, start + 7 * i : start + 7 * i + 3] for i in range(n)], axis=1)
    try:
        xy = np.asarray([o["xy"] for o in objects], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        return None
    if xy.shape != (n, 2) or np.abs(pos[0, :, :2] - xy).max() > START_TOLERANCE:
        return None
    return pos


def _role(spec: Mapping[str, Any], role: str) -> int | None:
    for i, o in enumerate(spec.get("objects") or []):
        if isinstance(o, Mapping) and o.get("role") == role:
            return i
    return None


def _goal(spec: Mapping[str, Any], pos: np.ndarray, tgt: int) -> np.ndarray | None:
    """(T, 3) goal-region centre, or None when the task / relation gives none."""
    task, relation, ref = spec.get("task"), spec.get("relation"), _role(spec, "reference")
    if task == "reach":
        return pos[:, tgt]
    if task == "lift":
        return np.broadcast_to(pos[0, tgt] + np.array([0.0, 0.0, LIFT_HEIGHT]), pos[:, tgt].shape).copy()
    if ref is None:
        return None
    if relation in ("on", "inside"):
        return pos[:, ref]
    if relation in RELATION_DIRECTIONS:
        objects = spec["objects"]
        try:
            gap = _footprint(objects[tgt]) + _footprint(objects[ref]) + RELATION_GAP / 2
        except (KeyError, TypeError, ValueError):
            return None
        goal = pos[:, ref].copy()
        goal[:, :2] += gap * np.asarray(RELATION_DIRECTIONS[relation])
        goal[:, 2] = pos[0, tgt, 2]
        return goal
    return None


def affordance_targets(
    spec: Mapping[str, Any], states: np.ndarray, proprio: np.ndarray, actions: np.ndarray, horizon: int
) -> dict[str, np.ndarray]:
    """Per-frame targets of one demo: `aff_<name>` (T, size) float32 and `aff_valid` (T, 4) bool.

    Args:
        spec: The demo's episode spec (parsed JSON).
        states: (T, S) flat states. proprio: (T, 15), ee_pos first. actions: (T, 7), gripper last.
        horizon: The policy's chunk size (actions per window).
    """
    T = len(proprio)
    if len(states) != T or len(actions) != T or horizon < 1:
        raise ValueError(f"states {len(states)}, proprio {T}, actions {len(actions)} frames, horizon {horizon}")
    out = {k: np.zeros((T, AFFORDANCES[k[4:]]), np.float32) for k in KEYS}
    valid = np.zeros((T, len(AFFORDANCES)), bool)
    ee = np.asarray(proprio[:, :3], dtype=np.float64)
    t = np.arange(T)
    pos = object_positions(spec, np.asarray(states, dtype=np.float64))
    tgt = _role(spec, "target")
    if pos is not None and tgt is not None:
        out["aff_object"][:] = pos[:, tgt]
        closed = np.asarray(actions[np.minimum(t + horizon - 1, T - 1), -1] > 0, np.float32)
        out["aff_grasp"][:] = np.concatenate([pos[:, tgt] - ee, closed[:, None]], axis=1)
        valid[:, 0] = valid[:, 1] = True
        goal = _goal(spec, pos, tgt)
        if goal is not None:
            out["aff_spatial"][:] = goal
            valid[:, 2] = True
    move = ee[np.minimum(t + horizon, T - 1)] - ee
    norm = np.linalg.norm(move, axis=1)
    ok = norm > MIN_MOVE
    out["aff_movement"][ok] = move[ok] / norm[ok, None]
    valid[:, 3] = ok
    out[VALID_KEY] = valid
    return out


class AffordanceDataset(Dataset):
    """The windows of a `DemoWindowDataset` with their affordance targets (`aff_*` keys), computed per demo once."""

    def __init__(self, base: Any, horizon: int) -> None:
        if not hasattr(base, "reader") or not hasattr(base, "index"):
            raise TypeError(f"AffordanceDataset wraps a DemoWindowDataset, got {type(base).__name__}")
        self.base, self.horizon = base, horizon
        self._cache: dict[int, dict[str, np.ndarray]] = {}

    @property
    def stats(self) -> dict:
        """The wrapped dataset's action / proprio statistics."""
        return self.base.stats

    def __len__(self) -> int:
        return len(self.base)

    def demo_targets(self, demo_idx: int) -> dict[str, np.ndarray]:
        """The per-frame targets of one demo (cached)."""
        if demo_idx not in self._cache:
            reader = self.base.reader
            arrays = reader.read_demo(demo_idx, keys=["proprio"])
            spec = reader.demos[demo_idx].spec
            targets = affordance_targets(
                spec if isinstance(spec, Mapping) else {}, arrays["states"], arrays["proprio"], arrays["actions"],
                self.horizon,
            )  # fmt: skip
            if not targets[VALID_KEY][:, :3].any():
                logger.warning(
                    "%s: no object/grasp/spatial affordance targets for demo %s (spec or state layout not "
                    "understood): those terms are masked", type(self).__name__, reader.demos[demo_idx].key,
                )  # fmt: skip
            self._cache[demo_idx] = targets
        return self._cache[demo_idx]

    def __getitem__(self, i: int) -> dict[str, Any]:
        item = self.base[i]
        demo_idx, t = (int(x) for x in self.base.index[i])
        item.update({k: v[t] for k, v in self.demo_targets(demo_idx).items()})
        return item
