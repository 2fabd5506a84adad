"""`csot-replay`: re-simulate recorded demos from their episode specs and actions, and report divergence.

For each demo the env is made from the file's attributes (env id and kwargs), reset to the demo's episode
(`reset(options={"episode": spec})`), and stepped with the recorded actions; `get_state()` is compared with
`states[t]` before every action t. Files whose states hold only MuJoCo's full physics state (no solver warm start,
env bookkeeping or step count; see `CSOTEnv.state_layout`) are compared on that part.

Replaying checks the states and actions only: the env replays without cameras. The recorded frames are
verified separately, by default: every dataset of each replayed demo, images included, is read in full and
its stored fletcher32 checksums must match (`integrity.verify_demo`). A demo passes when it reproduced and its
frames verified; `--states-only` skips the frames, and the report then says that images were not read.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from collections.abc import Callable, Sequence
from typing import Any

import h5py
import numpy as np

from csot_bench.cliargs import ArgumentParser, run_command
from csot_bench.data import schema
from csot_bench.data.integrity import DemoVerification, verify_file
from csot_bench.data.reader import DemoFileError, DemoReader

logger = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True)
class Divergence:
    """How far a replay strayed from the recorded states."""

    max_abs: float
    """Largest absolute difference over all steps and state entries."""
    first_step: int | None
    """First step whose state differs by more than the tolerance (None: none does)."""
    steps: int
    """Number of states compared."""
    frames: DemoVerification | None = None
    """What reading the demo's recorded frames found (None: not read, `frames=False`)."""

    @property
    def reproduced(self) -> bool:
        """True when no step diverged."""
        return self.first_step is None

    @property
    def ok(self) -> bool:
        """True when no step diverged and the recorded frames, if read, verified."""
        return self.reproduced and (self.frames is None or self.frames.ok)


def compare_states(recorded: np.ndarray, replayed: np.ndarray, atol: float) -> Divergence:
    """Compare (T, S) recorded and replayed state sequences.

    A shape mismatch (the state vector changed size) diverges at step 0 with an infinite distance; a replay
    shorter than the recording diverges at its first missing step.
    """
    recorded, replayed = np.asarray(recorded, np.float64), np.asarray(replayed, np.float64)
    if recorded.ndim != 2 or replayed.ndim != 2 or recorded.shape[1] != replayed.shape[1]:
        return Divergence(float("inf"), 0, len(recorded))
    n = min(len(recorded), len(replayed))
    diff = np.abs(recorded[:n] - replayed[:n]).max(axis=1) if n else np.zeros(0)
    diff = np.where(np.isnan(diff), np.inf, diff)
    bad = np.flatnonzero(diff > atol)
    first = int(bad[0]) if bad.size else (n if n < len(recorded) else None)
    return Divergence(float(diff.max()) if n else 0.0, first, len(recorded))


def replay_states(env: Any, spec: dict, actions: np.ndarray) -> np.ndarray:
    """States before each action when `env` replays `actions` from the episode `spec`: (T, S) float64.

    Stops early (shorter result) if the episode terminates or truncates before the last action.
    """
    env.reset(options={"episode": spec})
    states = []
    for t, action in enumerate(actions):
        states.append(np.asarray(env.unwrapped.get_state(), np.float64).copy())
        _, _, terminated, truncated, _ = env.step(action)
        if (terminated or truncated) and t < len(actions) - 1:
            break
    return np.stack(states) if states else np.zeros((0, 0))


def _as_recorded(env: Any, recorded: np.ndarray, replayed: np.ndarray) -> np.ndarray:
    """The full physics part of `replayed` when `recorded` holds only that part, else `replayed` unchanged."""
    layout = getattr(env.unwrapped, "state_layout", None)
    if layout is None or np.ndim(recorded) != 2 or replayed.ndim != 2:
        return replayed
    physics = layout()["physics"]
    if recorded.shape[1] == physics.stop != replayed.shape[1]:
        return replayed[:, physics]
    return replayed


def default_make_env(path: str) -> Any:
    """The env that generated a dataset file, from its `env_id` / `env_kwargs` attributes."""
    import gymnasium

    import csot_bench.envs  # noqa: F401  (registers the ids)

    with h5py.File(path, "r") as f:
        env_id = str(f.attrs[schema.ATTR_ENV_ID])
        kwargs = json.loads(f.attrs[schema.ATTR_ENV_KWARGS])
    # States do not depend on rendering: replay without cameras, which is much faster.
    return gymnasium.make(env_id, **{**kwargs, "obs_mode": "state"}, disable_env_checker=True)


def replay_file(
    path: str,
    demos: Sequence[int] | None = None,
    atol: float = 1e-9,
    make_env: Callable[[str], Any] = default_make_env,
    frames: bool = True,
) -> dict[str, Divergence]:
    """Replay demos of one file.

    Args:
        path: Dataset file.
        demos: Demo indices (positions in the file's demo list; default all).
        atol: Largest absolute state difference that still counts as reproduced.
        make_env: Builds the env for a file path (tests inject one).
        frames: Also read every recorded dataset of each demo (images included) and check its stored checksums.

    Returns:
        Demo key -> Divergence.

    Raises:
        DemoFileError: if the file is not a readable dataset.
        ValueError: if a demo index is out of range.
    """
    out: dict[str, Divergence] = {}
    with DemoReader([path]) as reader:
        n = len(reader.demos)
        indices = list(range(n) if demos is None else demos)
        bad = [i for i in indices if not -n <= i < n]
        if bad:
            raise ValueError(f"{path} has {n} demos (indices 0 to {n - 1}); --demos {bad} is out of range")
        checked = {}
        if frames:
            keys = [reader.demos[i].key for i in indices]
            checked = {v.demo: v for v in verify_file(path, keys)}
        env = make_env(path)
        try:
            for i in indices:
                ref = reader.demos[i]
                data = reader.read_demo(i, keys=())
                replayed = replay_states(env, ref.spec, data[schema.ACTIONS])
                div = compare_states(data[schema.STATES], _as_recorded(env, data[schema.STATES], replayed), atol)
                div = dataclasses.replace(div, frames=checked.get(ref.key))
                out[ref.key] = div
                logger.info(
                    "%s %s: max divergence %.3g, first diverging step %s", path, ref.key, div.max_abs, div.first_step
                )
        finally:
            env.close()
    return out


def build_parser() -> argparse.ArgumentParser:
    """Command-line parser of `csot-replay`."""
    p = ArgumentParser(prog="csot-replay", description=__doc__)
    p.add_argument("path", help="dataset file (HDF5, as written by csot-generate)")
    p.add_argument(
        "--demos",
        type=int,
        nargs="+",
        default=None,
        metavar="N",
        help="demo indices: 0-based positions in the file's demo list (default: all)",
    )
    p.add_argument(
        "--atol", type=float, default=1e-9, help="largest absolute state difference that still counts as reproduced"
    )
    p.add_argument(
        "--states-only",
        action="store_true",
        help="replay and compare states only; do not read the recorded frames (images) or check their checksums",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `csot-replay`; exit status 1 if any demo diverges, 2 on a user error (a bad file, say)."""
    parser = build_parser()

    def run() -> int:
        ns = parser.parse_args(argv)
        logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
        results = replay_file(ns.path, ns.demos, ns.atol, frames=not ns.states_only)
        print(f"{'demo':12s} {'steps':>6s} {'max |diff|':>12s}  {'diverges at':>11s}  recorded frames")
        for key, div in results.items():
            if div.frames is None:
                fr = "not read (--states-only)"
            elif div.frames.ok:
                v = div.frames
                fr = f"{v.frames} frames, {len(v.datasets)} datasets read, {len(v.checksummed)} checksums matched"
            else:
                fr = "CORRUPT " + "; ".join(f"{k}: {why}" for k, why in div.frames.errors)
            first = "-" if div.reproduced else str(div.first_step)
            print(f"{key:12s} {div.steps:6d} {div.max_abs:12.3g}  {first:>11s}  {fr}")
        diverged = [k for k, d in results.items() if not d.reproduced]
        corrupt = [k for k, d in results.items() if d.frames is not None and not d.frames.ok]
        line = f"{len(results) - len(diverged)}/{len(results)} demos reproduced within atol={ns.atol:g} (states)"
        if ns.states_only:
            line += "; recorded frames not read (--states-only): images unverified"
        else:
            line += f"; frames verified of {len(results) - len(corrupt)}/{len(results)} (every dataset read, checksums)"
        if diverged:
            line += f"; diverged: {', '.join(diverged)}"
        if corrupt:
            line += f"; corrupt frames: {', '.join(corrupt)}"
        print(line)
        return 1 if diverged or corrupt else 0

    return run_command("csot-replay", run, errors=(DemoFileError, OSError))


if __name__ == "__main__":
    sys.exit(main())
