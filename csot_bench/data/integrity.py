"""Naming the demos that a truncated dataset file has lost, and verifying every stored frame of a file.

Verification (`verify_demo`, `verify_file`): every dataset of a demo (the `obs/` streams, images included, and the
per-step arrays) is read in full; HDF5 checks each chunk's stored fletcher32 checksum (every dataset the writer
creates has one, `schema.dataset_options`) and gzip stream as it reads it, so a flipped byte is a read error there.
A dataset written without a checksum is read but only reported as unchecked. The result names, per demo, the frames,
the datasets read, the checksums matched and, for a failure, the dataset key and the first unreadable row.

Truncation: HDF5 refuses to open a truncated file at all ("truncated file: eof = A, ... stored_eof = B"), and its
metadata (the index of the demo groups) is written last, at the end of the file, so any truncation loses it.
To still say which demos were hit, the assembler stores a plain-JSON table of each demo's byte range in the
file's HDF5 user block (a reserved region at the start that HDF5 itself ignores); the reader consults it
when the file cannot be opened.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re

import h5py
import numpy as np

from csot_bench.data import schema

MAGIC = b"CSOT-BENCH-DEMO-INDEX\n"
_TRUNCATED = re.compile(r"truncated file: eof = (\d+).*stored_eof = (\d+)")


def userblock_size(num_demos: int) -> int:
    """User block size (a power of two >= 512, as HDF5 requires) that holds the index of `num_demos` demos."""
    need = len(MAGIC) + 64 + 48 * num_demos
    size = 512
    while size < need:
        size *= 2
    return size


def demo_byte_ranges(f: h5py.File) -> dict[str, list[int]]:
    """Demo key -> [first, last + 1] byte offsets (from the file start) of its data chunks in a flushed file."""
    ranges: dict[str, list[int]] = {}

    def visit(group_key: str, obj: object) -> None:
        if not isinstance(obj, h5py.Dataset):
            return
        if obj.chunks is None:
            start = obj.id.get_offset()
            spans = [] if start is None else [(start, start + obj.id.get_storage_size())]
        else:
            spans = [
                (c.byte_offset, c.byte_offset + c.size)
                for c in (obj.id.get_chunk_info(i) for i in range(obj.id.get_num_chunks()))
            ]
        for lo, hi in spans:
            rng = ranges.setdefault(group_key, [lo, hi])
            rng[0], rng[1] = min(rng[0], lo), max(rng[1], hi)

    for key in f[schema.DATA_GROUP]:
        f[schema.DATA_GROUP][key].visititems(lambda _n, obj, k=key: visit(k, obj))
    return ranges


def write_index(path: str, ranges: dict[str, list[int]], block: int) -> None:
    """Write the byte-range table into the user block of a closed file."""
    payload = MAGIC + json.dumps(ranges, separators=(",", ":")).encode() + b"\n"
    if len(payload) > block:
        raise ValueError(f"demo index of {len(payload)} bytes does not fit a user block of {block}")
    with open(path, "r+b") as fh:
        fh.write(payload + bytes(block - len(payload)))


def read_index(path: str) -> dict[str, list[int]] | None:
    """The byte-range table of a file's user block (None when it has none)."""
    with open(path, "rb") as fh:
        head = fh.read(len(MAGIC))
        if head != MAGIC:
            return None
        line = fh.readline(1 << 24)
    try:
        return json.loads(line)
    except ValueError:
        return None


def explain_open_error(path: str, exc: BaseException) -> tuple[str | None, str]:
    """Why HDF5 cannot open `path`: (the first lost demo or None, message).

    For a truncated file with a demo index, the first demo with data past the end is named, with the rest.
    """
    if not os.path.exists(path):
        return None, "no such file"
    if os.path.isdir(path):
        return None, "is a directory, not a dataset file"
    match = _TRUNCATED.search(str(exc))
    if not match:
        return None, f"cannot be opened as HDF5, corrupt or not an HDF5 file ({exc})"
    size = os.path.getsize(path)
    recorded = int(match[2])  # HDF5 reports eof past the user block but stored_eof from the file start
    text = f"truncated: the file has {size} of its {recorded} bytes"
    index = read_index(path)
    if index is None:
        return None, text + "; it has no demo index, so the damaged demos cannot be named"
    lost = sorted((k for k, (_, end) in index.items() if end > size), key=schema.demo_sort_key)
    if lost:
        shown = ", ".join(lost[:8]) + (f" and {len(lost) - 8} more" if len(lost) > 8 else "")
        text += f"; {len(lost)} of {len(index)} demos have data past the end ({shown})"
    else:
        text += "; all demo data is present but the HDF5 metadata at the end of the file is lost"
    return (lost[0] if lost else None), text + "; regenerate the file (csot-generate) or restore a copy"


@dataclasses.dataclass
class DemoVerification:
    """What reading one demo in full found."""

    path: str
    demo: str
    frames: int
    """Time steps of the demo (rows of its `actions`)."""
    datasets: list[str] = dataclasses.field(default_factory=list)
    """Keys (relative to the demo group, e.g. `obs/agentview_rgb`) of every dataset read."""
    checksummed: list[str] = dataclasses.field(default_factory=list)
    """Those with stored fletcher32 checksums, all of whose chunks matched."""
    unchecked: list[str] = dataclasses.field(default_factory=list)
    """Those stored without a checksum (read, but a wrong value would go unnoticed)."""
    errors: list[tuple[str, str]] = dataclasses.field(default_factory=list)
    """(dataset key, reason) of every dataset that could not be read or whose checksum did not match."""

    @property
    def ok(self) -> bool:
        return not self.errors

    def summary(self) -> str:
        """One line: frames read and checksums matched, or the failing keys."""
        images = sum(k.endswith(("_rgb", "_mask", "_depth")) for k in self.datasets)
        if self.ok:
            text = (
                f"{self.demo}: {self.frames} frames of {len(self.datasets)} datasets read ({images} image streams), "
                f"{len(self.checksummed)}/{len(self.datasets)} checksums matched"
            )
            return text + (f"; no stored checksum: {', '.join(self.unchecked)}" if self.unchecked else "")
        return "; ".join(f"{self.demo}, {key}: {why}" for key, why in self.errors)


def _first_bad_row(ds: h5py.Dataset) -> int | None:
    for t in range(ds.shape[0] if ds.shape else 0):
        try:
            ds[t]
        except (OSError, RuntimeError, ValueError):
            return t
    return None


def verify_demo(path: str, key: str, group: h5py.Group) -> DemoVerification:
    """Read every dataset of the demo group `group` (demo `key` of file `path`) in full (see the module docstring)."""
    actions = group.get(schema.ACTIONS)
    frames = int(actions.shape[0]) if isinstance(actions, h5py.Dataset) and actions.shape else 0
    result = DemoVerification(path, key, frames)
    names: list[str] = []
    group.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    for name in sorted(names):
        ds = group[name]
        result.datasets.append(name)
        try:
            np.asarray(ds[()])
        except (OSError, RuntimeError, ValueError) as exc:
            row = _first_bad_row(ds)
            where = f"row {row}" if row is not None else "its data"
            kind = "checksum mismatch or corrupt chunk" if ds.fletcher32 else "corrupt chunk"
            result.errors.append((name, f"{kind} at {where} ({exc})"))
            continue
        (result.checksummed if ds.fletcher32 else result.unchecked).append(name)
    return result


def verify_file(path: str, demos: list[str] | None = None) -> list[DemoVerification]:
    """`verify_demo` of the demos `demos` (keys; default every demo, in file order) of one file."""
    with h5py.File(path, "r") as f:
        data = f[schema.DATA_GROUP]
        keys = demos if demos is not None else sorted(data, key=schema.demo_sort_key)
        return [verify_demo(path, k, data[k]) for k in keys]
