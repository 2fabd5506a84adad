"""The staging folder `PATH.parts/` of a generation run, and the deterministic attempt plan.

Workers never write into the final file. Each attempt leaves exactly one file in the staging folder, written
atomically (`writer.atomic_h5` / `writer.atomic_write_text`):

- `<task>.<attempt:06d>.h5` for a successful attempt (the demo, same layout as a `data/demo_N` group), or
- `<task>.<attempt:06d>.fail.json` for a failed one (its seed and failure reason), so it is counted, not retried
  (except attempts that raised an exception, which a resume runs again).

`manifest.json` holds the arguments that determine the dataset's content; a resume with different ones is
refused. `lock` is held (flock) by the running generator so two runs cannot share one folder.

Determinism: attempt `a` of task `name` uses seed `episode_seed(base_seed, name, a)`, and the dataset keeps,
per task, the first N successful attempts in attempt order (`plan_task`). The result therefore depends neither
on worker scheduling nor on interruptions.
"""

from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import json
import logging
import os
import re
import zlib
from typing import Any

import h5py
import numpy as np

from csot_bench.data import schema, writer

logger = logging.getLogger(__name__)

MANIFEST = "manifest.json"
ERROR_PREFIX = "error: "
"""Failure reasons of attempts that raised; unlike expert failures they are re-run on a resume."""
LOCK = "lock"
_TASK_RE = re.compile(r"^[A-Za-z0-9_\-]+$")
_PART_RE = re.compile(r"^(?P<task>[A-Za-z0-9_\-]+)\.(?P<attempt>\d{6})\.(?P<kind>h5|fail\.json)$")


def episode_seed(base_seed: int, task: str, attempt: int) -> int:
    """Seed of attempt `attempt` of `task`: a 31-bit hash of (base seed, CRC-32 of the task name, attempt).

    Uses the task *name*, not its position, so selecting a subset of tasks does not change their episodes.
    """
    words = [int(base_seed) & 0xFFFFFFFF, zlib.crc32(task.encode("utf-8")), int(attempt)]
    return int(np.random.SeedSequence(words).generate_state(1)[0] >> 1)


@dataclasses.dataclass(frozen=True)
class Attempt:
    """Outcome of one finished attempt, as recorded in the staging folder."""

    task: str
    """Task name."""
    attempt: int
    """Attempt index within the task (0, 1, 2, ...)."""
    success: bool
    """Whether the expert succeeded (only successful attempts have a demo file)."""
    path: str
    """The part file (`.h5` or `.fail.json`)."""
    failure: str | None = None
    """Failure reason reported by the collector (failed attempts only)."""
    frames: int = 0
    """Steps the attempt simulated."""


def part_path(parts_dir: str, task: str, attempt: int, success: bool) -> str:
    """File name of an attempt's part in the staging folder."""
    if not _TASK_RE.match(task):
        raise ValueError(f"task name {task!r} must match {_TASK_RE.pattern} to be used in file names")
    return os.path.join(parts_dir, f"{task}.{attempt:06d}.{'h5' if success else 'fail.json'}")


def scan(parts_dir: str) -> dict[str, dict[int, Attempt]]:
    """Finished attempts in a staging folder: task -> attempt index -> Attempt.

    Leftover temporary files of a killed run are deleted; a demo part that cannot be opened (which atomic
    writes should make impossible, short of disk corruption) is deleted with a warning and so re-run.
    """
    found: dict[str, dict[int, Attempt]] = {}
    for name in sorted(os.listdir(parts_dir)):
        full = os.path.join(parts_dir, name)
        if name.startswith(".") and name.endswith(".tmp"):
            os.remove(full)
            continue
        match = _PART_RE.match(name)
        if not match:
            continue
        task, attempt, kind = match["task"], int(match["attempt"]), match["kind"]
        if kind == "h5":
            try:
                with h5py.File(full, "r") as f:
                    frames = int(f.attrs[schema.ATTR_NUM_SAMPLES])
            except (OSError, KeyError) as exc:
                logger.warning("removing unreadable part %s (%s); its attempt will be re-run", full, exc)
                os.remove(full)
                continue
            rec = Attempt(task, attempt, True, full, frames=frames)
        else:
            with open(full, encoding="utf-8") as fh:
                record = json.load(fh)
            if str(record.get("failure", "")).startswith(ERROR_PREFIX):
                logger.info("re-running %s: it raised %s", name, record["failure"])
                os.remove(full)  # an exception, not an expert failure: retried (the code may be fixed)
                continue
            rec = Attempt(task, attempt, False, full, record.get("failure"), int(record.get("steps", 0)))
        found.setdefault(task, {})[attempt] = rec
    return found


def plan_task(
    done: dict[int, Attempt], running: set[int], target: int, max_attempts: int
) -> tuple[list[int], list[int] | None]:
    """Which attempts of one task to launch next, and the selection once it is determined.

    Walks attempts 0, 1, 2, ... counting finished successes, and counting running or not-yet-run attempts as
    optimistic successes, until `target` is reached.

    Args:
        done: Finished attempts of the task.
        running: Attempt indices now being run.
        target: Number of successful demos wanted (N).
        max_attempts: Attempt indices stop below this bound.

    Returns:
        (attempt indices to launch now, in order; the selected attempt indices - the first `target` successes
        in attempt order - or None while not yet determined).
    """
    launch: list[int] = []
    successes: list[int] = []
    optimistic = 0
    for attempt in range(max_attempts):
        if optimistic >= target:
            break
        rec = done.get(attempt)
        if rec is not None:
            if rec.success:
                successes.append(attempt)
                optimistic += 1
            continue
        if attempt not in running:
            launch.append(attempt)
        optimistic += 1
    if not launch and not running and len(successes) >= target:
        return [], successes[:target]
    return launch, None


def manifest_diff(stored: dict[str, Any], wanted: dict[str, Any]) -> list[str]:
    """Human-readable differences `name: stored -> wanted` between two argument dicts."""
    return [
        f"{k}: {stored.get(k)!r} (in the existing run) != {wanted.get(k)!r} (now)"
        for k in sorted(set(stored) | set(wanted))
        if stored.get(k) != wanted.get(k)
    ]


class ArgumentMismatchError(ValueError):
    """A resume was asked with arguments that differ from those of the existing run or file."""


def code_fingerprint() -> str:
    """SHA-256 (first 16 hex digits) of the `csot_bench` sources that shape a demo (all but `csot_bench.data`)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    digest = hashlib.sha256()
    for folder, dirs, files in sorted(os.walk(root)):
        dirs[:] = sorted(d for d in dirs if d not in ("data", "__pycache__"))
        for name in sorted(f for f in files if f.endswith(".py")):
            full = os.path.join(folder, name)
            digest.update(os.path.relpath(full, root).encode())
            with open(full, "rb") as fh:
                digest.update(fh.read())
    return digest.hexdigest()[:16]


def open_staging(parts_dir: str, args: dict[str, Any]) -> int:
    """Create or resume a staging folder; return the file descriptor of its held lock.

    A resume under changed simulator or expert code (another `code_fingerprint`) is allowed with a warning:
    its demos would mix two code versions.

    Raises:
        ArgumentMismatchError: if the folder's manifest holds different content arguments.
        RuntimeError: if another generator holds the folder's lock.
    """
    os.makedirs(parts_dir, exist_ok=True)
    fd = os.open(os.path.join(parts_dir, LOCK), os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise RuntimeError(f"another csot-generate is writing {parts_dir} (its lock is held)") from None
    manifest = os.path.join(parts_dir, MANIFEST)
    if os.path.exists(manifest):
        with open(manifest, encoding="utf-8") as fh:
            payload = json.load(fh)
        stored = payload["args"]
        diff = manifest_diff(stored, args)
        if diff:
            os.close(fd)
            raise ArgumentMismatchError(
                f"refusing to resume {parts_dir}: arguments differ from the interrupted run's: "
                + "; ".join(diff)
                + f". Re-run with the same arguments, or delete {parts_dir} to start over."
            )
        if payload.get("code") != code_fingerprint():
            logger.warning(
                "the csot_bench code changed since %s was started (fingerprint %s, now %s): the resumed dataset "
                "mixes demos of both versions; delete the folder to start over",
                parts_dir,
                payload.get("code"),
                code_fingerprint(),
            )
    else:
        payload = {"format_version": schema.FORMAT_VERSION, "args": args, "code": code_fingerprint()}
        writer.atomic_write_text(manifest, json.dumps(payload, indent=2, sort_keys=True))
    return fd
