"""Naming the demos that a truncated dataset file has lost.

HDF5 refuses to open a truncated file at all ("truncated file: eof = A, ... stored_eof = B"), and its
metadata (the index of the demo groups) is written last, at the end of the file, so any truncation loses it.
To still say which demos were hit, the assembler stores a plain-JSON table of each demo's byte range in the
file's HDF5 user block (a reserved region at the start that HDF5 itself ignores); the reader consults it
when the file cannot be opened.
"""

from __future__ import annotations

import json
import os
import re

import h5py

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
