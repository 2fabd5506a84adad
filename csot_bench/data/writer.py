"""Writing demos into HDF5 groups, atomically.

Every file this module produces appears under its final name only once it is complete: it is written to a
temporary name in the same folder, flushed and fsynced, then `os.replace`d (atomic on POSIX), and the folder
is fsynced so the rename survives a power cut.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import h5py
import numpy as np

from csot_bench.data import schema


class DiskFullError(OSError):
    """Raised when the disk fills up while writing; no partial output is left under the final name."""


def write_demo(
    group: h5py.Group,
    obs: Mapping[str, np.ndarray],
    actions: np.ndarray,
    states: np.ndarray,
    rewards: np.ndarray,
    dones: np.ndarray,
    attrs: Mapping[str, Any],
) -> None:
    """Write one demo's arrays and attributes into an (empty) HDF5 group.

    Args:
        group: The `data/demo_N` group (or the root of a part file).
        obs: Observation key -> (T, ...) array; non-array entries such as `instruction` are skipped.
        actions: (T, 7) actions.
        states: (T, S) simulator states before each action.
        rewards: (T,) rewards.
        dones: (T,) done flags.
        attrs: Demo attributes (`instruction`, `task`, `episode_spec` JSON, `seed`, ...); None values skipped.

    Raises:
        ValueError: if the arrays do not share one leading length T >= 1.
    """
    arrays = {
        schema.ACTIONS: np.asarray(actions, dtype=np.float32),
        schema.STATES: np.asarray(states, dtype=np.float64),
        schema.REWARDS: np.asarray(rewards, dtype=np.float32),
        schema.DONES: np.asarray(dones, dtype=bool),
    }
    length = len(arrays[schema.ACTIONS])
    if length == 0:
        raise ValueError("a demo needs at least one action, got T=0")
    obs_arrays = {k: np.asarray(v) for k, v in obs.items() if isinstance(v, np.ndarray)}
    for key, value in [*arrays.items(), *obs_arrays.items()]:
        if value.shape[:1] != (length,):
            raise ValueError(f"{key} has shape {value.shape}, expected leading length T={length} (of actions)")
    for key, value in arrays.items():
        group.create_dataset(key, data=value, **schema.dataset_options(key, value.shape))
    obs_group = group.create_group(schema.OBS_GROUP)
    for key in sorted(obs_arrays):
        value = obs_arrays[key]
        obs_group.create_dataset(key, data=value, **schema.dataset_options(key, value.shape))
    for key, value in attrs.items():
        if value is not None:
            group.attrs[key] = value if not isinstance(value, (dict, list)) else json.dumps(value, sort_keys=True)
    group.attrs[schema.ATTR_NUM_SAMPLES] = length


SPACE_MARGIN = 1 << 20
"""Bytes kept free beyond every write's estimate (HDF5 metadata, the file system's own needs)."""


def ensure_space(folder: str, nbytes: int, what: str) -> None:
    """Raise DiskFullError before writing `nbytes` into `folder` if they would not fit.

    HDF5 can abort the whole process (a double free in its error path) when a write hits ENOSPC, so the
    space is checked first; the atomic writes remain the guarantee against a corrupt output if the disk
    fills up anyway.
    """
    free = shutil.disk_usage(folder).free
    if free < nbytes + SPACE_MARGIN:
        raise DiskFullError(
            errno.ENOSPC,
            f"disk full: writing {what} needs about {(nbytes + SPACE_MARGIN) / 2**20:.1f} MiB in {folder}, "
            f"{free / 2**20:.1f} MiB are free; nothing was written. Free some space and run the same "
            "command again to resume",
        )


def fsync_dir(path: str) -> None:
    """fsync a directory so that renames inside it are durable (no-op where unsupported)."""
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def temp_name(final: str) -> str:
    """Temporary name of `final` while it is being written (hidden, unique per process)."""
    folder, name = os.path.split(final)
    return os.path.join(folder, f".{name}.{os.getpid()}.tmp")


@contextlib.contextmanager
def atomic_h5(
    final: str, userblock_size: int = 0, after_close: Callable[[str], None] | None = None
) -> Iterator[h5py.File]:
    """Open a new HDF5 file that appears as `final` only once the `with` block completes without error.

    Args:
        final: Final path.
        userblock_size: HDF5 user block to reserve at the start of the file (0 or a power of two >= 512).
        after_close: Called with the temporary path once the file is closed, before it is renamed.

    Raises:
        DiskFullError: on ENOSPC (the temporary file is removed, `final` is untouched).
    """
    tmp = temp_name(final)
    try:
        with h5py.File(tmp, "w", libver="latest", userblock_size=userblock_size) as f:
            yield f
        if after_close is not None:
            after_close(tmp)
        _fsync_file(tmp)
        os.replace(tmp, final)
        fsync_dir(os.path.dirname(os.path.abspath(final)))
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        if _is_disk_full(exc):
            raise DiskFullError(errno.ENOSPC, f"disk full while writing {final}; nothing was left behind") from exc
        raise


def atomic_write_text(final: str, text: str) -> None:
    """Write a small text file atomically (temp + fsync + os.replace)."""
    tmp = temp_name(final)
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)
        fsync_dir(os.path.dirname(os.path.abspath(final)))
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        if _is_disk_full(exc):
            raise DiskFullError(errno.ENOSPC, f"disk full while writing {final}; nothing was left behind") from exc
        raise


def _fsync_file(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _is_disk_full(exc: BaseException) -> bool:
    """True if `exc` or anything in its cause chain is ENOSPC (h5py wraps it in a generic OSError)."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        # h5py reports HDF5's write failures as OSError or RuntimeError with errno only in the message.
        if getattr(exc, "errno", None) == errno.ENOSPC or "No space left" in str(exc) or "errno = 28" in str(exc):
            return True
        exc = exc.__cause__ or exc.__context__
    return False
