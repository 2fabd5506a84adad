"""Per-episode results as JSON lines, written by the parent process only, one fsynced line per episode.

Resume reads the file back: a torn last line (the run was killed mid-write) is dropped and cut off the file,
every complete line is kept, and an id seen twice keeps its first record.
"""

from __future__ import annotations

import json
import logging
import os
from typing import Any

log = logging.getLogger(__name__)

RESULTS_FILE = "results.jsonl"
CONFIG_FILE = "config.json"
TIMING_FIELDS = ("wall_time_s", "agent_time_s", "cpu_time_s", "traceback")
"""Fields that vary between identical runs (ignored when comparing runs)."""


def read_results(path: str, repair: bool = False) -> list[dict[str, Any]]:
    """Records of a results file in file order; a torn last line is dropped (and cut off the file if `repair`)."""
    if not os.path.exists(path):
        return []
    with open(path, "rb") as f:
        data = f.read()
    *complete, tail = data.split(b"\n")  # `tail` is what follows the last newline: empty unless torn
    keep_bytes = len(data) - len(tail)
    if tail.strip():
        log.warning("%s: dropping a torn last line (%d bytes)", path, len(tail))
    records, seen = [], set()
    for n, line in enumerate(complete):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except ValueError as exc:
            if n == len(complete) - 1:  # a damaged last line: the write that was interrupted
                log.warning("%s: dropping an unreadable last line: %s", path, exc)
                keep_bytes -= len(line) + 1
                break
            raise ValueError(f"{path}: line {n + 1} is not valid JSON ({exc}); the file is damaged") from exc
        if rec["id"] in seen:
            log.warning("%s: duplicate record of %s ignored", path, rec["id"])
            continue
        seen.add(rec["id"])
        records.append(rec)
    if repair and keep_bytes < len(data):
        with open(path, "r+b") as f:
            f.truncate(keep_bytes)
    return records


class ResultsWriter:
    """Appends one record per line, flushed and fsynced so a kill loses at most the line being written."""

    def __init__(self, path: str):
        self.path = path
        self._f = open(path, "a", encoding="utf-8")

    def write(self, record: dict[str, Any]) -> None:
        self._f.write(json.dumps(record, sort_keys=True) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def comparable(record: dict[str, Any]) -> dict[str, Any]:
    """A record without its timing fields (what equal runs agree on exactly)."""
    return {k: v for k, v in record.items() if k not in TIMING_FIELDS}
