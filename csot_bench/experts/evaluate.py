"""Expert success over a fixed list of seeds per suite, split and task (`python -m csot_bench.experts.evaluate`).

Prints one line per (suite, split, level, task) and the lowest rate; exits 1 if any is below the threshold.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from csot_bench.experts.scripted import EXPERTS
from csot_bench.suites import get_suite, suite_names


def expert_success(suite: str, split: str, level: int, task: str, seeds: range) -> tuple[float, list[int]]:
    """Success rate of the task's expert over `seeds` in the state observation mode, and the failing seeds."""
    env = get_suite(suite).make(split, level=level, task=task, obs_mode="state").unwrapped
    failed = []
    try:
        for seed in seeds:
            env.reset(seed=seed)
            expert = EXPERTS[task](np.random.default_rng([seed, 1]))
            info = {"success": False}
            for _ in range(env.episode.max_steps):
                _, _, terminated, truncated, info = env.step(expert.act(env.view, env.episode))
                if terminated or truncated:
                    break
            if not info["success"]:
                failed.append(seed)
    finally:
        env.close()
    return 1.0 - len(failed) / len(seeds), failed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--suites", nargs="+", default=list(suite_names(external=False)))
    parser.add_argument("--splits", nargs="+", default=["train", "test"])
    parser.add_argument("--levels", nargs="+", type=int, default=[2])
    parser.add_argument("--tasks", nargs="+", help="only these tasks (default: every task of each cell)")
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 per task")
    parser.add_argument("--threshold", type=float, default=0.9)
    parser.add_argument("--json", help="write the results to this file")
    args = parser.parse_args(argv)
    rows = []
    for suite in args.suites:
        for split in args.splits:
            for level in args.levels if split == "test" else [args.levels[0]]:
                for task in get_suite(suite).tasks(split, level):
                    if args.tasks and task not in args.tasks:
                        continue
                    rate, failed = expert_success(suite, split, level, task, range(args.seeds))
                    rows.append(
                        {
                            "suite": suite,
                            "split": split,
                            "level": level if split == "test" else 0,
                            "task": task,
                            "success": rate,
                            "failed_seeds": failed,
                        }
                    )
                    print(
                        f"{suite:9s} {split:5s} L{rows[-1]['level']} {task:13s} {rate:6.1%}  failed seeds {failed}",
                        flush=True,
                    )
    if not rows:
        parser.error(f"no (suite, split, level) cell has any of the tasks {args.tasks}")
    worst = min(r["success"] for r in rows)
    print(
        f"lowest expert success {worst:.1%} over {len(rows)} (suite, split, level, task) cells, {args.seeds} seeds each"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0 if worst >= args.threshold else 1


if __name__ == "__main__":
    sys.exit(main())
