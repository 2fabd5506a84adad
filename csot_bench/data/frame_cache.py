"""Decoded observation frames of a set of demo files, as memory-mapped `.npy` arrays, so that a trainer reads a
window without decompressing anything.

```python
reader = DemoReader(paths)
reader.attach_cache("data/cache/scene_train", keys=["agentview_rgb", "agentview_depth"])  # builds once
reader.get_window(demo_idx, t, ...)  # same windows as without the cache, read from the memory maps
```

A cache folder holds one array `<key>.npy` per observation key, shape (total frames, ...), the demos back to
back in the reader's order; `offsets.npy` (the first frame of each demo); and `meta.json` with the source files'
names, sizes and modification times. A cache whose sources changed, or that lacks a key, is rebuilt. Building
writes into `<dir>.tmp-<pid>` and renames it, so an interrupted build leaves no half cache behind.

Depth maps are stored as float16 (half the bytes; relative error <= 2**-11, 0.5 mm at 1 m) and read back as
float32; every other key keeps its dtype, so RGB, masks and camera parameters are bit-identical to the file.
The arrays are opened read-only and shared through the page cache by every process that maps them (the
DataLoader workers of one run, or several runs on the same data).
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

CACHE_VERSION = "csot-frame-cache-v1"
HALF_SUFFIXES = ("_depth",)
"""Keys stored as float16."""


def _sources(reader: Any) -> list[dict]:
    out = []
    for path in reader.paths:
        st = os.stat(path)
        out.append({"name": os.path.basename(path), "size": st.st_size, "mtime_ns": st.st_mtime_ns})
    return out


def _stored_dtype(key: str, dtype: np.dtype) -> np.dtype:
    return np.dtype(np.float16) if key.endswith(HALF_SUFFIXES) and dtype.kind == "f" else dtype


class FrameCache:
    """Read-only memory maps of the frames of `keys` (see the module docstring); pickles as its folder name.

    `reader` arguments are `csot_bench.data.reader.DemoReader`s (which import this module, not the reverse)."""

    def __init__(self, directory: str | os.PathLike, keys: Sequence[str], offsets: np.ndarray) -> None:
        self.directory = Path(directory)
        self.keys = tuple(keys)
        self.offsets = offsets
        self._arrays: dict[str, np.ndarray] = {}

    @classmethod
    def open_or_build(cls, reader: Any, directory: str | os.PathLike, keys: Sequence[str]) -> FrameCache:
        """The cache of `reader`'s files in `directory`, built (or rebuilt if stale or lacking a key) first."""
        directory = Path(directory)
        keys = [k for k in keys if k != "proprio"]  # the reader holds proprio in memory already
        unknown = sorted(set(keys) - set(reader.obs_keys))
        if unknown:
            raise ValueError(f"frame cache: keys {unknown} are not observation keys of {reader.paths}")
        meta = cls._read_meta(directory)
        if meta is None or meta["sources"] != _sources(reader) or not set(keys) <= set(meta["keys"]):
            wanted = sorted(set(keys) | set(meta["keys"] if meta and meta["sources"] == _sources(reader) else []))
            cls.build(reader, directory, wanted)
            meta = cls._read_meta(directory)
            assert meta is not None
        return cls(directory, keys, np.load(directory / "offsets.npy"))

    @staticmethod
    def _read_meta(directory: Path) -> dict | None:
        try:
            meta = json.loads((directory / "meta.json").read_text())
        except (OSError, ValueError):
            return None
        return meta if meta.get("version") == CACHE_VERSION else None

    @staticmethod
    def build(reader: Any, directory: str | os.PathLike, keys: Sequence[str]) -> None:
        """Decode every frame of `keys` from `reader`'s files into a fresh cache folder `directory`."""
        directory = Path(directory)
        lengths = np.array([d.num_samples for d in reader.demos], dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
        total = int(lengths.sum())
        tmp = directory.with_name(f"{directory.name}.tmp-{os.getpid()}")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        try:
            for key in keys:
                first = reader._obs_dataset(0, key)
                dtype = _stored_dtype(key, first.dtype)
                out = np.lib.format.open_memmap(
                    tmp / f"{key}.npy", mode="w+", dtype=dtype, shape=(total, *first.shape[1:])
                )
                for i in range(len(reader.demos)):
                    reader.read_obs_into(i, key, out[offsets[i] : offsets[i] + lengths[i]])
                out.flush()
                del out
            np.save(tmp / "offsets.npy", offsets)
            meta = {"version": CACHE_VERSION, "keys": list(keys), "sources": _sources(reader), "frames": total}
            (tmp / "meta.json").write_text(json.dumps(meta, indent=1) + "\n")
            if directory.exists():
                shutil.rmtree(directory)
            os.replace(tmp, directory)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def frames(self, demo_idx: int, key: str, start: int, stop: int) -> np.ndarray:
        """Frames start..stop-1 of demo `demo_idx` for `key`, in the file's dtype (depth: float16 -> float32)."""
        arr = self._arrays.get(key)
        if arr is None:
            arr = self._arrays[key] = np.load(self.directory / f"{key}.npy", mmap_mode="r")
        base = int(self.offsets[demo_idx])
        out = np.asarray(arr[base + start : base + stop])
        return out.astype(np.float32) if out.dtype == np.float16 else out

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_arrays"] = {}  # each process maps the files itself
        return state
