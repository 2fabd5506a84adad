"""Torch-free reader of CSOT-Bench demonstration files (the layout of `csot_bench.data.schema`).

```python
with DemoReader(["demos/scene_train.hdf5"]) as r:
    idx = r.window_index(obs_horizon=2, action_horizon=8)       # (N, 2) of (demo_idx, t)
    w = r.get_window(*idx[0], obs_horizon=2, action_horizon=8)  # obs (2, ...), actions (8, 7), action_is_pad (8,)
    r.stats["actions"]["q01"]                                    # (7,) float32
```
HDF5 handles are opened lazily and per process (a new pid reopens them), so the reader can be handed to the
workers of a torch DataLoader (fork or spawn); pickling drops the handles.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Iterator, Sequence
from typing import Any

import h5py
import numpy as np

from csot_bench.data import integrity, schema, stats
from csot_bench.data.frame_cache import FrameCache


class DemoFileError(ValueError):
    """A dataset file or one of its demos is truncated, corrupt or not in the expected layout."""

    def __init__(self, path: str, demo: str | None, reason: str) -> None:
        where = f"{path}, demo {demo}" if demo else path
        super().__init__(f"{where}: {reason}")
        self.path = path
        self.demo = demo


@dataclasses.dataclass(frozen=True)
class DemoRef:
    """Where one demo lives and what it is."""

    path: str
    """Dataset file."""
    key: str
    """Group name under `data/` (`demo_N`)."""
    task: str
    """Task name."""
    instruction: str
    """Language instruction."""
    num_samples: int
    """Number of frames (= actions) T."""
    spec: dict
    """Episode spec (rebuilds the episode with `env.reset(options={"episode": spec})`)."""


class DemoReader:
    """Demos of one or more dataset files, with observation-history / action-chunk windows.

    Args:
        paths: Dataset files (a single path is accepted too).

    Raises:
        DemoFileError: naming the file (and demo) if a file is truncated, corrupt or malformed.
    """

    def __init__(self, paths: Sequence[str | os.PathLike] | str | os.PathLike) -> None:
        if isinstance(paths, (str, os.PathLike)):
            paths = [paths]
        self.paths = [os.fspath(p) for p in paths]
        if not self.paths:
            raise ValueError("DemoReader needs at least one file path, got none")
        self.demos: list[DemoRef] = []
        self._file_of: list[int] = []
        self._actions: list[np.ndarray] = []  # per demo (T, 7) float32, cached: small and read constantly
        self._proprio: list[np.ndarray] = []  # per demo (T, 15) float32
        self.obs_keys: tuple[str, ...] = ()
        stored: list[dict] = []
        for i, path in enumerate(self.paths):
            stored.append(self._load_file(i, path))
        self.stats = stored[0] if len(self.paths) == 1 and stored[0] else self._combined_stats()
        self._handles: dict[int, h5py.File] = {}
        self._datasets: dict[tuple[int, str], h5py.Dataset] = {}
        self._pid = os.getpid()
        self._cache: FrameCache | None = None

    def attach_cache(self, directory: str | os.PathLike, keys: Sequence[str] | None = None) -> FrameCache:
        """Read the frames of `keys` (default: every observation key) from a memory-mapped `FrameCache` in
        `directory`, building it first if it is missing or stale; windows are the same (depth within float16)."""
        self._cache = FrameCache.open_or_build(self, directory, self.obs_keys if keys is None else keys)
        return self._cache

    # ----------------------------------------------------------------------------------------- opening

    def _load_file(self, index: int, path: str) -> dict:
        try:
            f = h5py.File(path, "r")
        except (OSError, ValueError) as exc:
            raise DemoFileError(path, *integrity.explain_open_error(path, exc)) from exc
        with f:
            try:
                if schema.DATA_GROUP not in f:
                    raise DemoFileError(path, None, f"no '{schema.DATA_GROUP}' group: not a CSOT-Bench demo file")
                keys = sorted(f[schema.DATA_GROUP].keys(), key=schema.demo_sort_key)
            except DemoFileError:
                raise
            except (ValueError, OSError, RuntimeError, KeyError, TypeError) as exc:
                raise DemoFileError(path, None, f"unreadable demo index, the file is corrupt ({exc})") from exc
            for key in keys:
                self._load_demo(index, path, key, f)
            try:
                return stats.read_stats(f)
            except (OSError, RuntimeError, KeyError, ValueError, TypeError) as exc:
                raise DemoFileError(path, None, f"unreadable stats group, the file is corrupt ({exc})") from exc

    def _load_demo(self, index: int, path: str, key: str, f: h5py.File) -> None:
        try:
            group = f[schema.DATA_GROUP][key]
            attrs = {k: group.attrs[k] for k in schema.DEMO_ATTRS}
            length = int(attrs[schema.ATTR_NUM_SAMPLES])
            obs = group[schema.OBS_GROUP]
            obs_keys = tuple(sorted(obs.keys()))
            for name in schema.PER_STEP_KEYS:
                if group[name].shape[:1] != (length,):
                    raise ValueError(f"{name} has shape {group[name].shape}, expected {length} steps")
            for name in obs_keys:
                ds = obs[name]
                if ds.shape[:1] != (length,):
                    raise ValueError(f"obs/{name} has shape {ds.shape}, expected {length} steps")
                ds[length - 1]  # the last frame reads: the data is all there
            actions = np.asarray(group[schema.ACTIONS][()], dtype=np.float32)
            proprio = np.asarray(obs[schema.PROPRIO][()], dtype=np.float32)
            spec = json.loads(attrs[schema.ATTR_EPISODE_SPEC])
        except (OSError, RuntimeError, KeyError, ValueError, TypeError) as exc:
            raise DemoFileError(path, key, f"truncated, corrupt or malformed ({type(exc).__name__}: {exc})") from exc
        if not self.obs_keys:
            self.obs_keys = obs_keys
        elif obs_keys != self.obs_keys:
            raise DemoFileError(path, key, f"observation keys {obs_keys} differ from the first demo's {self.obs_keys}")
        self.demos.append(
            DemoRef(path, key, str(attrs[schema.ATTR_TASK]), str(attrs[schema.ATTR_INSTRUCTION]), length, spec)
        )
        self._file_of.append(index)
        self._actions.append(actions)
        self._proprio.append(proprio)

    def _combined_stats(self) -> dict:
        if not self.demos:
            return {}
        return {schema.ACTIONS: stats.compute_stats(self._actions), schema.PROPRIO: stats.compute_stats(self._proprio)}

    # ----------------------------------------------------------------------------------------- handles

    def _obs_dataset(self, demo_idx: int, key: str) -> h5py.Dataset:
        """The (cached) dataset `obs/<key>` of a demo: a lookup by name costs ~60 us, a frame read ~400."""
        if os.getpid() != self._pid:
            self._group(demo_idx)  # resets the caches
        cached = self._datasets.get((demo_idx, key))
        if cached is None:
            cached = self._datasets[(demo_idx, key)] = self._group(demo_idx)[schema.OBS_GROUP][key]
        return cached

    def read_obs_into(self, demo_idx: int, key: str, out: np.ndarray) -> None:
        """Read every frame of `obs/<key>` of a demo into `out` (cast to its dtype) without keeping the dataset
        open: an open dataset keeps its chunk cache (up to 1 MiB), so reading a whole file through the cached
        handles of `_obs_dataset` holds several GiB once every demo and key has been read."""
        self._group(demo_idx)[schema.OBS_GROUP][key].read_direct(out)

    def _group(self, demo_idx: int) -> h5py.Group:
        if os.getpid() != self._pid:  # forked: never share HDF5 handles with the parent
            self._handles, self._datasets, self._pid = {}, {}, os.getpid()
        i = self._file_of[demo_idx]
        if i not in self._handles:
            self._handles[i] = h5py.File(self.paths[i], "r")
        return self._handles[i][schema.DATA_GROUP][self.demos[demo_idx].key]

    def close(self) -> None:
        """Close every open file handle (the reader reopens them if used again)."""
        if os.getpid() == self._pid:
            for f in self._handles.values():
                f.close()
        self._handles, self._datasets = {}, {}

    def __enter__(self) -> DemoReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_handles"], state["_datasets"] = {}, {}
        return state

    def __len__(self) -> int:
        return len(self.demos)

    # ----------------------------------------------------------------------------------------- access

    def window_index(self, obs_horizon: int = 1, action_horizon: int = 1) -> np.ndarray:
        """(N, 2) int64 array of (demo_idx, t) for every frame t of every demo (windows are padded)."""
        _check_horizons(obs_horizon, action_horizon)
        parts = [
            np.stack([np.full(d.num_samples, i), np.arange(d.num_samples)], axis=1) for i, d in enumerate(self.demos)
        ]
        return np.concatenate(parts).astype(np.int64) if parts else np.zeros((0, 2), np.int64)

    def get_window(
        self, demo_idx: int, t: int, obs_horizon: int = 1, action_horizon: int = 1, keys: Sequence[str] | None = None
    ) -> dict[str, Any]:
        """Observation history and action chunk around frame t of one demo.

        Args:
            demo_idx: Index into `demos`.
            t: Frame index, 0 <= t < num_samples.
            obs_horizon: Frames t-obs_horizon+1 .. t; frame 0 is repeated before the start.
            action_horizon: Actions t .. t+action_horizon-1; the last action is repeated past the end.
            keys: Observation keys to read (default: all of `obs_keys`).

        Returns:
            obs key -> (obs_horizon, ...) array; "actions" (action_horizon, 7) float32; "action_is_pad"
            (action_horizon,) bool; "instruction" and "task" strings.

        Raises:
            DemoFileError: naming file and demo if the data cannot be read.
        """
        _check_horizons(obs_horizon, action_horizon)
        ref = self.demos[demo_idx]
        if not 0 <= t < ref.num_samples:
            raise IndexError(f"t={t} outside demo {ref.key} of {ref.num_samples} frames")
        first = max(0, t - obs_horizon + 1)
        obs_rows = np.clip(np.arange(t - obs_horizon + 1, t + 1), 0, None) - first  # into the read slice
        out: dict[str, Any] = {}
        try:
            for key in self.obs_keys if keys is None else keys:
                if key == schema.PROPRIO:  # cached in memory
                    out[key] = self._proprio[demo_idx][first : t + 1][obs_rows]
                elif self._cache is not None and key in self._cache.keys:
                    out[key] = self._cache.frames(demo_idx, key, first, t + 1)[obs_rows]
                else:
                    out[key] = self._obs_dataset(demo_idx, key)[first : t + 1][obs_rows]
        except (OSError, RuntimeError, KeyError) as exc:
            raise DemoFileError(ref.path, ref.key, f"cannot read observations ({exc})") from exc
        rows = np.arange(t, t + action_horizon)
        out["actions"] = self._actions[demo_idx][np.minimum(rows, ref.num_samples - 1)]
        out["action_is_pad"] = rows >= ref.num_samples
        out["instruction"] = ref.instruction
        out["task"] = ref.task
        return out

    def read_demo(self, demo_idx: int, keys: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """All arrays of one demo: obs keys plus `actions`, `states`, `rewards`, `dones`."""
        ref = self.demos[demo_idx]
        try:
            group = self._group(demo_idx)
            out = {k: group[schema.OBS_GROUP][k][()] for k in (self.obs_keys if keys is None else keys)}
            out.update({k: group[k][()] for k in schema.PER_STEP_KEYS})
        except (OSError, RuntimeError, KeyError) as exc:
            raise DemoFileError(ref.path, ref.key, f"cannot read demo data ({exc})") from exc
        return out

    def iter_demos(self, keys: Sequence[str] | None = None) -> Iterator[tuple[DemoRef, dict[str, np.ndarray]]]:
        """Yield (DemoRef, arrays of `read_demo`) for every demo in order."""
        for i, ref in enumerate(self.demos):
            yield ref, self.read_demo(i, keys)

    def iter_frames(self, keys: Sequence[str] | None = None) -> Iterator[dict[str, Any]]:
        """Yield one dict per frame: obs keys at t, "actions" (7,), "demo_idx", "t", "task", "instruction"."""
        for i, (ref, arrays) in enumerate(self.iter_demos(keys)):
            for t in range(ref.num_samples):
                frame = {k: arrays[k][t] for k in (self.obs_keys if keys is None else keys)}
                frame.update(actions=arrays["actions"][t], demo_idx=i, t=t, task=ref.task, instruction=ref.instruction)
                yield frame

    def verify(self) -> None:
        """Read every byte of every demo (checksums included); raises DemoFileError on the first bad one."""
        for i in range(len(self.demos)):
            self.read_demo(i)


def _check_horizons(obs_horizon: int, action_horizon: int) -> None:
    if obs_horizon < 1:
        raise ValueError(f"obs_horizon must be >= 1, got {obs_horizon}")
    if action_horizon < 1:
        raise ValueError(f"action_horizon must be >= 1, got {action_horizon}")
