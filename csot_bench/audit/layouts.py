"""Audit of the relation tasks' start layouts (`python -m csot_bench.audit.layouts`).

For push and place-beside it samples episodes the way the suites do, in the train split and in every test level of
every suite where the task appears, and prints per task, cell and instructed relation where the target starts relative to the reference: the
fraction of start bearings in each relation's sector (`RELATION_SECTOR` either side of its direction) or in the
gaps between sectors, and the fraction of episodes where any relation already holds at reset (this must be 0). A
layout that gave the relation away would show the instructed relation's row differing from the others.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter

import numpy as np

from csot_bench.episodes.sampler import sample_episode
from csot_bench.suites import get_suite
from csot_bench.tasks.base import RELATION_DIRECTIONS, RELATION_SECTOR, relation_holds_xy, table_radii

AUDITED = ("push", "place-beside")
"""The tasks whose goal is a spatial relation of the target to the reference object."""
SECTORS = (*RELATION_DIRECTIONS, "gap")
"""Where a start bearing can fall: one of the relation sectors, or the gaps between them."""
CELLS = (("scene", "train", 1),) + tuple(
    (suite, "test", level) for suite in ("scene", "object", "task", "compound") for level in (1, 2, 3)
)
"""(suite, split, level) cells the audit draws from, in turn."""


def start_sector(episode) -> str:
    """The sector of the target's start bearing from the reference (a relation name, or `gap`)."""
    t, r = (np.asarray(o.xy, dtype=np.float64) for o in episode.objects[:2])
    ox, oy = t - r
    for relation, (dx, dy) in RELATION_DIRECTIONS.items():
        if ox * dx + oy * dy >= math.hypot(ox, oy) * math.cos(RELATION_SECTOR):
            return relation
    return "gap"


def holds_at_reset(episode) -> list[str]:
    """The relations that already hold between target and reference in the episode's start layout."""
    radii = table_radii(episode)
    t, r = episode.objects[0].xy, episode.objects[1].xy
    return [rel for rel in RELATION_DIRECTIONS if relation_holds_xy(rel, t, r, radii[0], radii[1])]


def audit(task: str, suite: str, split: str, level: int, n: int = 2000, seed: int = 0) -> dict[str, dict]:
    """Per instructed relation of `task` in `suite`/`split`/`level`: episode count, count of start bearings per
    sector, count of episodes where any relation holds at reset and where the instructed one does, over `n`
    episodes."""
    rng = np.random.default_rng([seed, AUDITED.index(task), CELLS.index((suite, split, level))])
    rows: dict[str, dict] = {}
    for k in range(n):
        episode = sample_episode(rng, suite, split, level, task, k)
        row = rows.setdefault(episode.relation, {"n": 0, "sectors": Counter(), "any_holds": 0, "instructed_holds": 0})
        row["n"] += 1
        row["sectors"][start_sector(episode)] += 1
        held = holds_at_reset(episode)
        row["any_holds"] += bool(held)
        row["instructed_holds"] += episode.relation in held
    return dict(sorted(rows.items()))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=2000, help="episodes per task and cell")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    bad = 0
    print(f"{'task':13s} {'cell':15s} {'instructed':12s} {'n':>5s} " + " ".join(f"{s:>11s}" for s in SECTORS))
    print(f"{'':47s} (fraction of start bearings per sector; last column: any relation holds at reset)")
    for task in AUDITED:
        for suite, split, level in CELLS:
            if task not in get_suite(suite).tasks(split, level):
                continue
            cell = f"{suite}/{split}/L{level if split == 'test' else 0}"
            for relation, row in audit(task, suite, split, level, args.episodes, args.seed).items():
                fractions = " ".join(f"{row['sectors'][s] / row['n']:11.3f}" for s in SECTORS)
                print(
                    f"{task:13s} {cell:15s} {relation:12s} {row['n']:5d} {fractions} {row['any_holds'] / row['n']:6.3f}"
                )
                bad += row["any_holds"]
    print("no relation holds at reset in any episode" if not bad else f"a relation holds at reset in {bad} episodes")
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
