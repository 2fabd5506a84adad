"""Audit of scenes at rest (`python -m csot_bench.audit.rest`): nothing moves unless the robot moves it.

For every (suite, split, level) cell it draws episodes the way the suites do, holds the arm still (zero action) for
the longest task's step limit and records how far each object drifts from where it settled after reset. An object
that rolls or topples by itself fails the "every object the instruction does not ask to move stays where it was"
part of the predicates through no action of the agent, and it moves only in the cells whose pools hold it: a
held-out factor would then carry a dynamic perturbation that no agent caused. Prints one row per cell (episodes,
episodes with a drift over DRIFT, the worst drift, the categories that drifted); exits 1 if any episode drifted.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from dataclasses import replace

import numpy as np

from csot_bench.episodes.sampler import sample_episode
from csot_bench.suites import get_suite

DRIFT = 0.005
"""Largest drift (m) of an object left alone that the audit accepts (a quarter of STAY_DISTANCE)."""
SETTLE_STEPS = 5
"""Steps after reset before the drift is measured from (objects come to rest on the table)."""
HOLD_STEPS = 400
"""Steps the arm holds still: the longest task's step limit."""
CELLS = (("scene", "train", 1),) + tuple((suite, "test", level) for suite in ("scene", "object") for level in (1, 2, 3))
"""Cells the audit draws from: the train distribution and every level of the two suites whose test pools differ
(scene: distractors, textures, lighting; object: categories, scales, placements); task and compound cells reuse
these pools."""


def drifts(env, episode, steps: int = HOLD_STEPS) -> np.ndarray:
    """Largest distance (m) each object of `episode` moves from its pose SETTLE_STEPS after reset while the arm
    holds still for `steps` steps (or until the episode ends)."""
    env.reset(options={"episode": episode})
    view, n = env.view, len(episode.objects)
    hold = np.zeros(env.action_space.shape, dtype=np.float32)
    start, worst = None, np.zeros(n)
    for t in range(steps):
        _, _, terminated, truncated, _ = env.step(hold)
        here = np.array([view.pos(i) for i in range(n)])
        if t + 1 == SETTLE_STEPS:
            start = here
        elif start is not None:
            worst = np.maximum(worst, np.linalg.norm(here - start, axis=1))
        if terminated or truncated:
            break
    return worst


def audit(suite: str, split: str, level: int, n: int = 40, seed: int = 0) -> dict:
    """Episodes, episodes with an object drifting over DRIFT, the worst drift (m) and whose, the drifting categories over
    `n` episodes of `suite`/`split`/`level` (tasks in turn; each held as long as HOLD_STEPS allows)."""
    entry = get_suite(suite)
    tasks = entry.tasks(split, level)
    rng = np.random.default_rng([seed, CELLS.index((suite, split, level))])
    env = entry.make(split, level=level, obs_mode="state").unwrapped
    row = {"n": 0, "drifted": 0, "worst": 0.0, "worst_category": "-", "categories": Counter()}
    try:
        for k in range(n):
            episode = sample_episode(rng, suite, split, level, tasks[k % len(tasks)], k)
            episode = replace(episode, max_steps=HOLD_STEPS)  # a reach episode would end after 80 steps
            moved = drifts(env, episode)
            row["n"] += 1
            if moved.max() > row["worst"]:
                row["worst"], row["worst_category"] = float(moved.max()), episode.objects[int(moved.argmax())].category
            over = [episode.objects[i].category for i in np.flatnonzero(moved > DRIFT)]
            row["drifted"] += bool(over)
            row["categories"].update(over)
    finally:
        env.close()
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=40, help="episodes per cell")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    bad = 0
    print(f"{'cell':15s} {'episodes':>8s} {'drifted':>8s} {'worst (mm)':>10s} {'worst of':16s} categories that drifted")
    for suite, split, level in CELLS:
        row = audit(suite, split, level, args.episodes, args.seed)
        cell = f"{suite}/{split}/L{level if split == 'test' else 0}"
        cats = ", ".join(f"{c} x{k}" for c, k in row["categories"].most_common()) or "-"
        print(
            f"{cell:15s} {row['n']:8d} {row['drifted']:8d} {1000 * row['worst']:10.1f} {row['worst_category']:16s} {cats}",
            flush=True,
        )
        bad += row["drifted"]
    print(f"no object drifted more than {1000 * DRIFT:.0f} mm" if not bad else f"objects drifted in {bad} episodes")
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
