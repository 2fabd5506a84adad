"""Expert success table of the external suites (train and test levels 1-3, fixed seeds), for the README.

    python -m csot_bench.external.report [--seeds N]
"""

from __future__ import annotations

import argparse

import numpy as np

from csot_bench.external.collect import expert_success
from csot_bench.external.fetch_scene import TASK_CLASSES
from csot_bench.external.metaworld_scene import DEFAULT_TASKS

CONDITIONS = (("train", 1), ("test", 1), ("test", 2), ("test", 3))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="episodes (seeds 0..N-1) per task and condition")
    args = parser.parse_args()
    rows = [("CSOT/MetaWorld-Scene-v0", t) for t in DEFAULT_TASKS] + [("CSOT/Fetch-Scene-v0", t) for t in TASK_CLASSES]
    header = ["train", "test L1", "test L2", "test L3"]
    print(f"| {'env id':24s} | {'task':24s} | " + " | ".join(f"{h:7s}" for h in header) + " |")
    print("|" + "-" * 26 + "|" + "-" * 26 + "|" + "|".join("-" * 9 for _ in header) + "|")
    totals: dict[tuple[str, str], list[float]] = {}
    for env_id, task in rows:
        rates = [expert_success(env_id, task, split, level, range(args.seeds))[0] for split, level in CONDITIONS]
        for cond, rate in zip(header, rates):
            totals.setdefault((env_id, cond), []).append(rate)
        print(f"| {env_id:24s} | {task:24s} | " + " | ".join(f"{r:7.0%}" for r in rates) + " |")
    for env_id in dict(rows):
        print(f"| {env_id:24s} | {'mean':24s} | " + " | ".join(f"{np.mean(totals[(env_id, c)]):7.0%}" for c in header) + " |")


if __name__ == "__main__":
    main()
