"""A leaderboard submission (`leaderboards/schema.json`) from a finished evaluation run.

A submission carries the run's `agent_access` record: what the harness handed the agent (its name, version,
declared `privileged`, `obs_mode`, the observation keys it received, whether those held masks or the simulator
state, whether it was bound to the simulator), written into the run's provenance when the run started. Its
`digest` is the sha256 of the canonical JSON (`canonical_json`) of the config, episode lists, results, splits,
total and access record. The digest detects a hand edit of any of those (the validator recomputes it); it does
not authenticate anything: whoever edits a submission and recomputes the digest forges a consistent one.
"""

from __future__ import annotations

import datetime as dt
import hashlib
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


DIGEST_FIELDS = ("config", "episode_lists", "results", "splits", "total", "agent_access")
"""The submission fields the digest covers."""
STATE_KEY = "state"
"""How the access record names the flat simulator-state vector of obs_mode "state" (not a dict key)."""


def observation_keys(privileged: bool, obs_mode: str, cameras: tuple[str, ...] | list[str]) -> list[str]:
    """The keys of what the harness hands an agent: the core env's observation in `obs_mode` passed through the
    harness's rule (`csot_bench.eval.worker.agent_view`); the flat state vector is named STATE_KEY."""
    from csot_bench.envs.spaces import observation_space
    from csot_bench.eval.worker import agent_view

    space = observation_space(obs_mode, tuple(cameras), 16)
    view = agent_view(space.sample(), privileged, obs_mode)
    return sorted(view) if isinstance(view, dict) else [STATE_KEY]


def access_record(
    name: str, version: str, privileged: bool, obs_mode: str, cameras: tuple[str, ...] | list[str]
) -> dict[str, Any]:
    """The agent's observation access as the harness grants it (see the module docstring)."""
    keys = observation_keys(privileged, obs_mode, cameras)
    return {
        "name": name,
        "version": str(version),
        "privileged": bool(privileged),
        "obs_mode": obs_mode,
        "obs_keys": keys,
        "masks": any(k.endswith("_mask") for k in keys),
        "state": STATE_KEY in keys,
        "simulator": bool(privileged),
    }


def agent_access(agent: Any, name: str, cameras: tuple[str, ...] | list[str]) -> dict[str, Any]:
    """The access record of an agent instance evaluated under `name` (what `EpisodeRunner` grants it)."""
    return access_record(
        name,
        str(getattr(agent, "version", "unknown")),
        bool(getattr(agent, "privileged", False)),
        agent.obs_mode,
        cameras,
    )


def implied_privileged(access: dict[str, Any]) -> bool:
    """Whether an access record makes its results privileged: declared so, or handed masks, the simulator state,
    or the simulator itself."""
    return bool(access["privileged"] or access["masks"] or access["state"] or access["simulator"])


def canonical_json(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def submission_digest(sub: dict[str, Any]) -> str:
    """sha256 over the canonical JSON of the DIGEST_FIELDS of `sub` (detects edits; anyone can recompute it)."""
    return hashlib.sha256(canonical_json({k: sub.get(k) for k in DIGEST_FIELDS}).encode()).hexdigest()


def provenance(access: dict[str, Any] | None = None) -> dict[str, Any]:
    """What a submission records about where the evaluation ran: commit, versions, hardware, start date and, given
    one, the agent's access record (`agent_access`)."""
    commit, dirty = git_commit()
    prov = {
        "commit": commit,
        "dirty": dirty,
        "csot_bench_version": csot_bench.__version__,
        "hardware": hardware(),
        "date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }
    if access is not None:
        prov["agent_access"] = access
    return prov


def _cell(k: int, n: int) -> dict[str, Any]:
    lo, hi = wilson(k, n)
    return {"episodes": n, "successes": k, "success": k / n, "ci_low": lo, "ci_high": hi}


def build_submission(
    cfg: EvalConfig, records: list[dict[str, Any]], notes: str = "", prov: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The submission dict: per (suite, split, level) and per (suite, split) success with Wilson CI and counts.

    `prov` is the run's provenance (commit, versions, hardware, date at the start, the agent's access record);
    it must hold the access record (`agent_access`), which the per-episode records must agree with.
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
    access = (prov or {}).get("agent_access")
    if access is None:
        raise ValueError(
            "the run's provenance has no record of the agent's observation access (a run started by an older "
            "csot-eval): evaluate again into a new --out"
        )
    if access["name"] != cfg.agent:
        raise ValueError(
            f"the run's access record is of agent {access['name']!r}, the configuration's is {cfg.agent!r}"
        )
    privileged = implied_privileged(access)
    bad = [r["id"] for r in records if bool(r["privileged"]) != privileged or r.get("agent", cfg.agent) != cfg.agent]
    if bad:
        raise ValueError(
            f"{len(bad)} episode records (first {bad[0]}) disagree with the run's access record (agent "
            f"{cfg.agent!r}, privileged {privileged})"
        )
    total = sum(bool(r["success"]) for r in records)
    sub = {
        "schema_version": SCHEMA_VERSION,
        "agent": cfg.agent,
        "version": access["version"],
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
        "agent_access": access,
    }
    sub["digest"] = submission_digest(sub)
    return sub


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
