"""`csot-eval carry`: start a run on the current episode lists from a run on an earlier version of them.

A new list version often redraws only some lists. Every list whose checksum is the same in both versions holds the
same episodes bit for bit, so its records are carried over; the records of the other lists are left out, and
running `csot-eval` with the old run's arguments and `--out NEW` then plays only those (a resume). The carried run
must have been measured with the simulator of today for the carried lists' episodes: a checksum covers the episodes,
not the physics that plays them. `carried.json` in the new directory names the source, the lists carried and the
lists left to play.
"""

from __future__ import annotations

import json
import os
import shutil
from typing import Any

from csot_bench.episodes.lists import EPISODE_LIST_VERSION
from csot_bench.eval.config import EvalConfig, save_config
from csot_bench.eval.results import CONFIG_FILE, RESULTS_FILE, ResultsWriter, read_results
from csot_bench.eval.runner import PROVENANCE_FILE
from csot_bench.eval.selection import list_checksums

CARRIED_FILE = "carried.json"


class CarryError(ValueError):
    pass


def carry_run(src: str, out: str) -> tuple[EvalConfig, dict[str, Any]]:
    """Write `out`: `src`'s configuration on the current lists and its records of the lists that did not change;
    returns the new config and what `carried.json` says."""
    path = os.path.join(src, CONFIG_FILE)
    if not os.path.exists(path):
        raise CarryError(f"{src} is not an evaluation directory (no {CONFIG_FILE})")
    with open(path) as f:
        old = json.load(f)
    if os.path.exists(os.path.join(out, RESULTS_FILE)) or os.path.exists(os.path.join(out, CONFIG_FILE)):
        raise CarryError(f"{out} already holds a run; carry into a new directory")
    old_sums = old.get("list_checksums") or {}
    if not old_sums:
        raise CarryError(f"{src}/{CONFIG_FILE} records no list checksums")
    cfg = EvalConfig.from_dict({**old, "episode_list_version": EPISODE_LIST_VERSION, "list_checksums": {}, "out": out})
    cfg.list_checksums = list_checksums(cfg.suite, cfg.split)
    same = sorted(name for name, digest in cfg.list_checksums.items() if old_sums.get(name) == digest)
    redrawn = sorted(name for name in cfg.list_checksums if name not in same)
    records = [r for r in read_results(os.path.join(src, RESULTS_FILE)) if r.get("list") in same]
    os.makedirs(out, exist_ok=True)
    save_config(cfg, os.path.join(out, CONFIG_FILE))
    with ResultsWriter(os.path.join(out, RESULTS_FILE)) as w:
        for rec in records:
            w.write(rec)
    if os.path.exists(os.path.join(src, PROVENANCE_FILE)):
        shutil.copyfile(os.path.join(src, PROVENANCE_FILE), os.path.join(out, PROVENANCE_FILE))
    note = {
        "source": src,
        "source_list_version": old.get("episode_list_version"),
        "list_version": EPISODE_LIST_VERSION,
        "carried_lists": same,
        "carried_episodes": len(records),
        "lists_to_play": redrawn,
    }
    with open(os.path.join(out, CARRIED_FILE), "w") as f:
        json.dump(note, f, indent=1)
    return cfg, note
