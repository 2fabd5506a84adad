"""Torch Dataset over CSOT-Bench / robomimic-layout demo files, through `csot_bench.data.reader.DemoReader`.

Each item is one window: observation keys at frame t (the leading obs-horizon dim dropped when it is 1), the
action chunk t .. t+H-1 (`actions` (H, 7), `action_is_pad` (H,)) and the instruction. The default collate of a
DataLoader turns a list of items into the batched observation dict that the policies' processors take.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from torch.utils.data import Dataset

DEPTH_SUFFIXES = ("_depth", "_intrinsics", "_extrinsics")
"""Observation keys that a dataset has only when written with `csot-generate --depth`."""


class DemoWindowDataset(Dataset):
    """Windows (demo_idx, t) of every frame of every demo.

    Args:
        paths: Dataset files.
        action_horizon: Actions per window (the policy's chunk size).
        obs_horizon: Observation frames per window; 1 gives arrays without the history dim.
        keys: Observation keys to read (None: all), or a function of the files' keys that returns them.
            Missing ones raise a ValueError naming them (and `csot-generate --depth` for depth keys).
        max_windows: Keep only the first N windows (tests, overfitting checks).
        cache_dir: Folder of a memory-mapped frame cache of these files and keys (`csot_bench.data.frame_cache`),
            built on first use; None reads the HDF5 files directly.
    """

    def __init__(
        self,
        paths: Sequence[str | os.PathLike],
        action_horizon: int,
        obs_horizon: int = 1,
        keys: Sequence[str] | Callable[[tuple[str, ...]], Sequence[str]] | None = None,
        max_windows: int | None = None,
        cache_dir: str | os.PathLike | None = None,
    ) -> None:
        from csot_bench.data.reader import DemoReader

        self.reader = DemoReader(list(paths))
        if callable(keys):  # chosen from the keys the files have (e.g. masks only where present)
            keys = keys(tuple(self.reader.obs_keys))
        if keys is not None:
            missing = sorted(set(keys) - set(self.reader.obs_keys))
            if missing:
                hint = ""
                if any(k.endswith(DEPTH_SUFFIXES) for k in missing):
                    hint = "; depth and camera parameters are stored by csot-generate --depth"
                raise ValueError(
                    f"dataset {list(paths)} lacks observation keys {missing} (has {list(self.reader.obs_keys)}){hint}"
                )
        self.keys = None if keys is None else list(keys)
        if cache_dir is not None:
            self.reader.attach_cache(cache_dir, self.keys)
        self.obs_horizon, self.action_horizon = obs_horizon, action_horizon
        self.index = self.reader.window_index(obs_horizon, action_horizon)
        if max_windows is not None:
            self.index = self.index[:max_windows]

    @property
    def stats(self) -> dict[str, dict[str, np.ndarray]]:
        """Action / proprio statistics stored in (or combined over) the files."""
        return self.reader.stats

    def __len__(self) -> int:
        return len(self.index)

    def task_balanced_weights(self) -> np.ndarray:
        """Per-window sampling probabilities that give every task the same share of the samples (its windows
        drawn uniformly), instead of a share proportional to its frames (push demos are several times longer
        than reach demos)."""
        tasks = np.array([self.reader.demos[int(d)].task for d, _ in self.index])
        names, inverse, counts = np.unique(tasks, return_inverse=True, return_counts=True)
        return 1.0 / (len(names) * counts[inverse])

    def __getitem__(self, i: int) -> dict[str, Any]:
        demo_idx, t = (int(x) for x in self.index[i])
        w = self.reader.get_window(demo_idx, t, self.obs_horizon, self.action_horizon, keys=self.keys)
        if self.obs_horizon == 1:
            w = {
                k: (v[0] if isinstance(v, np.ndarray) and k not in ("actions", "action_is_pad") else v)
                for k, v in w.items()
            }
        w["actions"] = np.asarray(w["actions"], dtype=np.float32)
        return w
