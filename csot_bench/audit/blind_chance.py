"""Blind baselines against their chance on the fixed lists (`python -m csot_bench.audit.blind_chance`).

Given a `csot-eval` run of a blind baseline (`scripted-relation-blind` or `scripted-instruction-blind`), the
`csot-eval` run of the scripted agent on the same lists and one or more cross-success tables
(`python -m csot_bench.audit.cross_success --json FILE`), it prints per instructed task the episodes, the chance
and the measured success. The chance of an episode is `episode_chance` with a table whose diagonal (task, task) is
the scripted agent's success on that task in its run and whose other entries are the tables' pairs, pooled over the
files. Both runs must have been played on the package's current lists (their checksums are compared).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
from collections import defaultdict

from csot_bench.agents.blind import BLIND_AGENTS, episode_chance
from csot_bench.audit.cross_success import pooled, read_pairs, table
from csot_bench.eval.config import load_config
from csot_bench.eval.results import CONFIG_FILE, RESULTS_FILE, read_results
from csot_bench.eval.selection import list_checksums, select_episodes


@dataclasses.dataclass(frozen=True)
class Row:
    agent: str
    task: str
    episodes: int
    chance: float
    """Mean chance over the row's episodes."""
    measured: float

    @property
    def sd(self) -> float:
        """Binomial standard deviation of the measured rate at the chance level."""
        return math.sqrt(self.chance * (1 - self.chance) / self.episodes)


def _records(run: str) -> tuple[str, list[dict]]:
    """The agent and the records of run directory `run`, refused if it was played on other lists."""
    path = os.path.join(run, CONFIG_FILE)
    if not os.path.exists(path):
        raise ValueError(f"{run} is not an evaluation directory (no {CONFIG_FILE})")
    cfg = load_config(path)
    if cfg.list_checksums != list_checksums(cfg.suite, cfg.split):
        raise ValueError(f"{run} was played on other episode lists ({cfg.episode_list_version}) than the package's")
    return cfg.agent, read_results(os.path.join(run, RESULTS_FILE))


def own_success(records: list[dict]) -> dict[tuple[str, str], float]:
    """(task, task) -> the success rate of `records` on that task: the table's diagonal."""
    counts: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    for r in records:
        counts[r["task"]][0] += 1
        counts[r["task"]][1] += bool(r["success"])
    return {(t, t): k / n for t, (n, k) in counts.items()}


def blind_rows(blind_run: str, scripted_run: str, tables: list[str]) -> list[Row]:
    """Per instructed task of the blind run: its episodes, chance and measured success."""
    agent, records = _records(blind_run)
    if agent not in {a.name for a in BLIND_AGENTS}:
        raise ValueError(
            f"{blind_run} is a run of {agent!r}, not of a blind baseline ({[a.name for a in BLIND_AGENTS]})"
        )
    scripted, own = _records(scripted_run)
    if scripted != "scripted":
        raise ValueError(f"{scripted_run} is a run of {scripted!r}, not of the scripted agent")
    ids = {r["id"] for r in records}
    played = [r for r in own if r["id"] in ids]
    if len(played) != len(ids):
        raise ValueError(f"{scripted_run} lacks {len(ids) - len(played)} of the episodes of {blind_run}")
    rates = {k: v for k, v in table(pooled(p for f in tables for p in read_pairs(f))).items() if k[0] != k[1]}
    rates.update(own_success(played))
    specs = {ref.id: ref.spec for ref in select_episodes("all", "all")}
    by_task: dict[str, list[float]] = defaultdict(lambda: [0, 0, 0.0])
    for r in records:
        row = by_task[r["task"]]
        row[0] += 1
        row[1] += bool(r["success"])
        row[2] += episode_chance(agent, specs[r["id"]], rates)
    return [Row(agent, t, n, c / n, k / n) for t, (n, k, c) in sorted(by_task.items())]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="csot-eval run directories of blind baselines")
    parser.add_argument("--scripted", required=True, help="csot-eval run directory of the scripted agent")
    parser.add_argument("--tables", nargs="+", required=True, help="cross-success --json files, pooled")
    args = parser.parse_args(argv)
    try:
        rows = [row for run in args.runs for row in blind_rows(run, args.scripted, args.tables)]
    except (ValueError, OSError) as e:
        parser.exit(2, f"{parser.prog}: {e}\n")
    print("| agent | task | episodes | chance % | measured % | (measured - chance) / sd |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        z = (r.measured - r.chance) / r.sd if r.sd else 0.0
        print(f"| {r.agent} | {r.task} | {r.episodes} | {100 * r.chance:.1f} | {100 * r.measured:.1f} | {z:+.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
