"""Assembling the final dataset file from the staging folder's demo parts."""

from __future__ import annotations

import datetime
import importlib.metadata
import json
import logging
import os
from collections.abc import Mapping, Sequence
from typing import Any

import h5py

from csot_bench.data import integrity, schema, stats, writer
from csot_bench.data.staging import Attempt, code_fingerprint
from csot_bench.labels import MASK_LABELS

logger = logging.getLogger(__name__)


def package_version() -> str:
    """Installed version of the `csot-bench` distribution ("unknown" when not installed)."""
    try:
        return importlib.metadata.version("csot-bench")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def file_attrs(
    env_id: str,
    env_kwargs: Mapping[str, Any],
    generation_args: Mapping[str, Any],
    run_info: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Root attributes of a dataset file (see `schema`), JSON-encoding the dict-valued ones."""
    return {
        schema.ATTR_FORMAT_VERSION: schema.FORMAT_VERSION,
        schema.ATTR_ENV_ID: env_id,
        schema.ATTR_ENV_KWARGS: json.dumps(dict(env_kwargs), sort_keys=True),
        schema.ATTR_PACKAGE_VERSION: package_version(),
        schema.ATTR_MASK_LABELS: json.dumps({str(k): v for k, v in MASK_LABELS.items()}),
        schema.ATTR_CREATED: datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        schema.ATTR_GENERATION_ARGS: json.dumps(dict(generation_args), sort_keys=True),
        "generation_run": json.dumps(dict(run_info or {}), sort_keys=True),
        "code_fingerprint": code_fingerprint(),
    }


def assemble(
    out: str, tasks: Sequence[str], selected: Mapping[str, Sequence[Attempt]], attrs: Mapping[str, Any]
) -> int:
    """Write the final dataset to `out` atomically (via a temporary file and `os.replace`).

    Demos are numbered `demo_0, demo_1, ...` task by task in the order of `tasks`, each task's demos in
    attempt order. The normalization statistics are computed and stored before the file gets its final name,
    so `out` is either absent or complete.

    Args:
        out: Final path of the dataset.
        tasks: Task order.
        selected: Task -> its selected successful attempts (part files).
        attrs: Root attributes (`file_attrs`).

    Returns:
        Number of demos written.

    Raises:
        writer.DiskFullError: if the disk fills up (nothing is left at `out` or its temporary name).
    """
    parts = sum(os.path.getsize(rec.path) for task in tasks for rec in selected[task])
    folder = os.path.dirname(os.path.abspath(out))
    writer.ensure_space(folder, parts + parts // 20, out)  # chunks are copied as they are, not recompressed
    index = 0
    total = 0
    block = integrity.userblock_size(sum(len(selected[t]) for t in tasks))
    ranges: dict[str, list[int]] = {}
    with writer.atomic_h5(out, block, lambda tmp: integrity.write_index(tmp, ranges, block)) as f:
        for key, value in attrs.items():
            f.attrs[key] = value
        data = f.create_group(schema.DATA_GROUP)
        for task in tasks:
            for rec in selected[task]:
                with h5py.File(rec.path, "r") as src:
                    group = data.create_group(schema.demo_key(index))
                    for name in src:
                        src.copy(src[name], group, name=name)
                    for name, value in src.attrs.items():
                        group.attrs[name] = value
                    total += int(src.attrs[schema.ATTR_NUM_SAMPLES])
                index += 1
        data.attrs["total"] = total
        data.attrs["num_demos"] = index
        env_args = {
            "env_name": attrs.get(schema.ATTR_ENV_ID),
            "type": "csot_bench",
            "env_kwargs": json.loads(attrs.get(schema.ATTR_ENV_KWARGS, "{}")),
        }
        data.attrs["env_args"] = json.dumps(env_args, sort_keys=True)
        if index:
            stats.write_stats(f, stats.dataset_stats(f))
        f.flush()
        ranges.update(integrity.demo_byte_ranges(f))
    logger.info("wrote %s: %d demos, %d frames", out, index, total)
    return index
