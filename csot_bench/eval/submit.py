"""A leaderboard submission (`leaderboards/schema.json`) from a finished evaluation run."""

from __future__ import annotations

import datetime as dt
import json
import os
import platform
import subprocess
from typing import Any

import csot_bench
from csot_bench.episodes.lists import EPISODE_LIST_VERSION
from csot_bench.eval.config import EvalConfig
from csot_bench.eval.stats import wilson

SCHEMA_VERSION = "csot-leaderboard-v1"


def git_commit(path: str | None = None) -> tuple[str | None, bool | None]:
    """(HEAD commit, working tree has changes) of the repository holding `path`, or (None, None)."""
    path = path or os.path.dirname(os.path.abspath(csot_bench.__file__))
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=path, capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None, None
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=path,
            capture_output=True,
            text=True,
            timeout=30,
        )
        return head.stdout.strip(), bool(dirty.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        return None, None


def hardware() -> dict[str, Any]:
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")), cpu)
    except OSError:
        pass
    return {
        "platform": platform.platform(),
        "cpu": cpu or "unknown",
        "cpu_count": os.cpu_count() or 1,
        "python": platform.python_version(),
    }


def provenance() -> dict[str, Any]:
    """What a submission records about where the evaluation ran: commit, versions, hardware, start date."""
    commit, dirty = git_commit()
    return {
        "commit": commit,
        "dirty": dirty,
        "csot_bench_version": csot_bench.__version__,
        "hardware": hardware(),
        "date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }


def _cell(k: int, n: int) -> dict[str, Any]:
    lo, hi = wilson(k, n)
    return {"episodes": n, "successes": k, "success": k / n, "ci_low": lo, "ci_high": hi}


def build_submission(
    cfg: EvalConfig, records: list[dict[str, Any]], notes: str = "", prov: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The submission dict: per (suite, split, level) and per (suite, split) success with Wilson CI and counts.

    `prov` is the run's provenance (commit, versions, hardware, date at the start); default: as of now.
    """
    if not cfg.list_checksums:
        raise ValueError("the configuration has no episode-list checksums: it did not come from run_eval")
    if cfg.shard != (0, 1):
        raise ValueError(f"a submission needs the whole evaluation, not shard {cfg.shard}: merge the shards first")
    cells: dict[tuple, list[int]] = {}
    for r in records:
        for key in ((r["suite"], r["split"], r["level"]), (r["suite"], r["split"])):
            c = cells.setdefault(key, [0, 0])
            c[0] += bool(r["success"])
            c[1] += 1
    results = [{"suite": k[0], "split": k[1], "level": k[2], **_cell(*v)} for k, v in cells.items() if len(k) == 3]
    splits = [{"suite": k[0], "split": k[1], **_cell(*v)} for k, v in cells.items() if len(k) == 2]
    prov = prov or provenance()
    privileged = any(r["privileged"] for r in records)
    agent_version = next((r.get("agent_version") for r in records if r.get("agent_version")), None)
    total = sum(bool(r["success"]) for r in records)
    return {
        "schema_version": SCHEMA_VERSION,
        "agent": cfg.agent,
        "version": str(agent_version or "unknown"),
        "privileged": privileged,
        "csot_bench_version": prov["csot_bench_version"],
        "commit": prov["commit"],
        "dirty": prov["dirty"],
        "config": cfg.result_fields(),
        "checkpoint_hash": cfg.checkpoint_hash,
        "episode_lists": {"version": EPISODE_LIST_VERSION, "checksums": dict(cfg.list_checksums)},
        "results": sorted(results, key=lambda x: (x["suite"], x["split"], x["level"])),
        "splits": sorted(splits, key=lambda x: (x["suite"], x["split"])),
        "total": _cell(total, len(records)),
        "errors": sum(bool(r.get("error")) for r in records),
        "hardware": prov["hardware"],
        "date": prov["date"],
        "notes": notes,
    }


def write_submission(path: str, submission: dict[str, Any]) -> None:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        json.dump(submission, f, indent=1)
        f.write("\n")


def read_provenance(out: str) -> dict[str, Any] | None:
    path = os.path.join(out, "provenance.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)
