"""Normalization statistics of actions and proprioception, computed once when a dataset is assembled."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import h5py
import numpy as np

from csot_bench.data import schema


def compute_stats(chunks: Iterable[np.ndarray]) -> dict[str, np.ndarray]:
    """Per-dimension statistics over all rows of a sequence of (T_i, D) arrays.

    Args:
        chunks: Arrays of equal trailing dimension D (one per demo).

    Returns:
        `{"mean", "std", "q01", "q99", "min", "max"}` -> (D,) float32. `std` is the population standard
        deviation; `q01`/`q99` are the 1st and 99th percentiles (linear interpolation, numpy's default).

    Raises:
        ValueError: if there are no rows.
    """
    arrays = [np.asarray(c, dtype=np.float64) for c in chunks]
    if not arrays or sum(len(a) for a in arrays) == 0:
        raise ValueError("cannot compute statistics of an empty set of arrays")
    x = np.concatenate(arrays, axis=0)  # (N, D)
    q01, q99 = np.quantile(x, [0.01, 0.99], axis=0)
    out = {
        "mean": x.mean(axis=0),
        "std": x.std(axis=0),
        "q01": q01,
        "q99": q99,
        "min": x.min(axis=0),
        "max": x.max(axis=0),
    }
    return {k: v.astype(np.float32) for k, v in out.items()}


def write_stats(f: h5py.File, stats: Mapping[str, Mapping[str, np.ndarray]]) -> None:
    """Store `{key: {stat: array}}` under `stats/<key>/<stat>` (replacing an existing group)."""
    if schema.STATS_GROUP in f:
        del f[schema.STATS_GROUP]
    group = f.create_group(schema.STATS_GROUP)
    for key, values in stats.items():
        sub = group.create_group(key)
        for name, value in values.items():
            sub.create_dataset(name, data=np.asarray(value, dtype=np.float32))


def read_stats(f: h5py.File) -> dict[str, dict[str, np.ndarray]]:
    """Read the `stats/` group written by `write_stats` (empty dict when absent)."""
    if schema.STATS_GROUP not in f:
        return {}
    return {
        key: {name: np.asarray(ds[()]) for name, ds in group.items()} for key, group in f[schema.STATS_GROUP].items()
    }


def dataset_stats(f: h5py.File) -> dict[str, dict[str, np.ndarray]]:
    """Compute the statistics of `schema.STATS_KEYS` over every demo of an open dataset file."""
    data = f[schema.DATA_GROUP]
    keys = sorted(data.keys(), key=schema.demo_sort_key)
    return {
        schema.ACTIONS: compute_stats(data[k][schema.ACTIONS][()] for k in keys),
        schema.PROPRIO: compute_stats(data[k][schema.OBS_GROUP][schema.PROPRIO][()] for k in keys),
    }
