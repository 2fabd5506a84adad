"""A valid submission built from synthetic records (no simulation), for the validation tests to break."""

from __future__ import annotations

import numpy as np

from csot_bench.eval.config import EvalConfig
from csot_bench.eval.selection import list_checksums, select_episodes
from csot_bench.eval.submit import access_record, build_submission, provenance


def make_submission(agent: str = "random", privileged: bool = False, p: float = 0.3, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    cfg = EvalConfig(agent=agent, suite="all", split="all", episodes=2, list_checksums=list_checksums("all", "all"))
    records = [
        {
            "id": r.id,
            "suite": r.suite,
            "split": r.split,
            "level": r.level,
            "success": bool(rng.random() < p),
            "privileged": privileged,
            "agent_version": "1",
            "error": None,
        }
        for r in select_episodes("all", "all", 2)
    ]
    access = access_record(agent, "1", privileged, "state" if privileged else "rgb", cfg.cameras)
    return build_submission(cfg, records, notes="synthetic", prov=provenance(access))
