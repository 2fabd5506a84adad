"""`csot-eval merge`: shards of one evaluation (`--shard i/n`, run anywhere) into the whole run's results."""

from __future__ import annotations

import dataclasses
import logging
import os
from typing import Any

from csot_bench.eval.config import EvalConfig, load_config, save_config
from csot_bench.eval.results import CONFIG_FILE, RESULTS_FILE, ResultsWriter, read_results
from csot_bench.eval.selection import select_episodes

log = logging.getLogger(__name__)


class MergeError(ValueError):
    pass


def merge_runs(dirs: list[str], out: str) -> tuple[EvalConfig, list[dict[str, Any]]]:
    """Check the shards belong to one evaluation and do not overlap; write `out`'s config and results."""
    if not dirs:
        raise MergeError("nothing to merge")
    cfgs = []
    for d in dirs:
        path = os.path.join(d, CONFIG_FILE)
        if not os.path.exists(path):
            raise MergeError(f"{d} is not an evaluation directory (no {CONFIG_FILE})")
        cfgs.append(load_config(path))
    base = cfgs[0]
    for d, cfg in zip(dirs[1:], cfgs[1:]):
        diffs = cfg.differences(base, ignore=("shard",))
        if diffs:
            raise MergeError(f"{d} is from another evaluation than {dirs[0]}: " + "; ".join(diffs))
        if cfg.shard[1] != base.shard[1]:
            raise MergeError(f"{d} is shard {cfg.shard[0]}/{cfg.shard[1]}, {dirs[0]} is one of {base.shard[1]}")
    shards = [c.shard[0] for c in cfgs]
    if len(set(shards)) != len(shards):
        raise MergeError(f"overlapping shards: indices {sorted(shards)} of {base.shard[1]}")
    n = base.shard[1]
    whole = dataclasses.replace(base, shard=(0, 1), out=out)
    order = {r.id: i for i, r in enumerate(select_episodes(whole.suite, whole.split, whole.episodes))}
    merged: dict[str, dict[str, Any]] = {}
    for d, cfg in zip(dirs, cfgs):
        allowed = {r.id for r in select_episodes(cfg.suite, cfg.split, cfg.episodes, cfg.shard)}
        for rec in read_results(os.path.join(d, RESULTS_FILE)):
            if rec["id"] not in allowed:
                raise MergeError(f"{d}: episode {rec['id']} does not belong to shard {cfg.shard[0]}/{n}")
            if rec["id"] in merged:
                raise MergeError(f"episode {rec['id']} is in more than one shard")
            merged[rec["id"]] = rec
    missing = [i for i in order if i not in merged]
    if set(shards) != set(range(n)) or missing:
        log.warning(
            "merged %d of %d episodes (shards %s of %d): the result is partial",
            len(merged),
            len(order),
            sorted(shards),
            n,
        )
    records = sorted(merged.values(), key=lambda r: order[r["id"]])
    os.makedirs(out, exist_ok=True)
    if os.path.exists(os.path.join(out, RESULTS_FILE)):
        raise MergeError(f"{out} already holds results; merge into a new directory")
    save_config(whole, os.path.join(out, CONFIG_FILE))
    with ResultsWriter(os.path.join(out, RESULTS_FILE)) as w:
        for rec in records:
            w.write(rec)
    return whole, records
