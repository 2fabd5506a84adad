"""Cross-success table of the task experts (`python -m csot_bench.audit.cross_success`): the blind baselines'
chance levels (`csot_bench.agents.blind`) are computed from it.

For each instructed task it draws episodes of a suite split the way the env does (`env.reset(seed=...)`), and on
each episode it runs, in state mode, the expert of every guess `scripted-instruction-blind` can draw there, grouped
by cross-table key (`cross_key`: the guessed task, or "<task> (other relation)"; one relation drawn uniformly from
the key's, as the agent would), with the goal `dataclasses.replace(episode, task=guess, relation=relation)` while
the env judges the instructed task. It prints per pair the episodes, the successes of the instructed task and the
rate with its 95% Wilson interval, then both blind baselines' chance levels on the measured episodes (`chance_level`
with the measured table); `--json` writes the rows, which `read_table` turns into the `expert_success`
argument of `chance_level`. It exits 1 when it played nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections import defaultdict
from collections.abc import Iterable

import numpy as np

from csot_bench.agents.blind import BLIND_AGENTS, chance_level, cross_key, guesses
from csot_bench.eval.stats import wilson
from csot_bench.experts.scripted import EXPERTS
from csot_bench.suites import get_suite


@dataclasses.dataclass(frozen=True)
class Pair:
    """One cell of the cross-success table."""

    guess: str
    """Guessed task, with `OTHER_RELATION` for a relation other than the instructed one."""
    instructed: str
    """Instructed task (the one the env judges)."""
    episodes: int
    """Episodes the guess was played on."""
    successes: int
    """Episodes that ended in the instructed task's success."""

    @property
    def rate(self) -> float:
        return self.successes / self.episodes

    def interval(self) -> tuple[float, float]:
        """Wilson 95% interval of the rate."""
        return wilson(self.successes, self.episodes)


def _play(env, episode, guess: tuple[str, str | None], rng: np.random.Generator) -> bool:
    """Run the expert of `guess` on `episode` (the env judging the instructed task); whether it ended in success."""
    env.reset(options={"episode": episode})
    goal = dataclasses.replace(episode, task=guess[0], relation=guess[1])
    expert = EXPERTS[guess[0]](rng)
    while True:
        _, _, terminated, truncated, _ = env.step(expert.act(env.view, goal).astype(np.float32))
        if terminated or truncated:
            return bool(terminated)


def measure(suite: str, split: str, level: int, task: str, seeds: Iterable[int]) -> tuple[list[Pair], list]:
    """The cross-success pairs of instructed `task` on the episodes `env.reset(seed=s)` draws for `s` in `seeds`
    (state mode), and those episodes: every cross key the instruction-blind agent can draw on each episode (which
    holds the relation-blind agent's), played once per episode."""
    env = get_suite(suite).make(split, level=level, task=task, obs_mode="state").unwrapped
    counts: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    episodes = []
    try:
        for seed in seeds:
            env.reset(seed=int(seed))
            episode = env.episode
            episodes.append(episode)
            by_key: dict[str, list[tuple[str, str | None]]] = defaultdict(list)
            for guess in guesses(episode):
                by_key[cross_key(guess, episode)[0]].append(guess)
            rng = np.random.default_rng([int(seed), 2])
            for key in sorted(by_key):
                options = by_key[key]
                guess = options[int(rng.integers(len(options)))]
                counts[key][0] += 1
                counts[key][1] += _play(env, episode, guess, rng)
    finally:
        env.close()
    return [Pair(guess, task, n, k) for guess, (n, k) in sorted(counts.items())], episodes


def table(pairs: Iterable[Pair]) -> dict[tuple[str, str], float]:
    """The `expert_success` argument of `chance_level`: (guess, instructed) -> rate."""
    return {(p.guess, p.instructed): p.rate for p in pairs}


def read_pairs(path: str) -> list[Pair]:
    """The pairs of a `--json` file."""
    with open(path) as f:
        rows = json.load(f)["pairs"]
    return [Pair(r["guess"], r["instructed"], r["episodes"], r["successes"]) for r in rows]


def pooled(pairs: Iterable[Pair]) -> list[Pair]:
    """Pairs of the same (guess, instructed) summed: tables measured on several cells as one."""
    counts: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0])
    for p in pairs:
        counts[(p.guess, p.instructed)][0] += p.episodes
        counts[(p.guess, p.instructed)][1] += p.successes
    return [Pair(g, i, n, k) for (g, i), (n, k) in sorted(counts.items())]


def read_table(path: str) -> dict[tuple[str, str], float]:
    """The table of a `--json` file."""
    return table(read_pairs(path))


def main(argv: list[str] | None = None) -> int:
    from csot_bench.tasks import TASKS

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", default="scene")
    parser.add_argument("--split", default="train", choices=["train", "test"])
    parser.add_argument("--level", type=int, default=1, help="test level (a train split has one)")
    parser.add_argument("--tasks", nargs="+", default=None, help="instructed tasks (default: the split's)")
    parser.add_argument("--episodes", type=int, default=60, help="episodes (seeds 0..N-1) per instructed task")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--json", help="write the pairs to this file")
    args = parser.parse_args(argv)
    tasks = args.tasks or get_suite(args.suite).tasks(args.split, args.level)
    unknown = sorted(set(tasks) - set(TASKS))
    if unknown:
        parser.error(f"unknown tasks {unknown}; valid: {sorted(TASKS)}")
    seeds = range(args.first_seed, args.first_seed + args.episodes)
    pairs: list[Pair] = []
    chances: dict[str, dict[str, float]] = {}
    cell = f"{args.suite} {args.split} L{args.level if args.split == 'test' else 0}"
    print(f"{cell}, seeds {seeds.start}..{seeds.stop - 1}")
    print(f"{'guess':30s} {'instructed':13s} {'episodes':>8s} {'successes':>9s} {'rate':>7s}  95% interval")
    for task in tasks:
        measured, episodes = measure(args.suite, args.split, args.level, task, seeds)
        for pair in measured:
            lo, hi = pair.interval()
            print(
                f"{pair.guess:30s} {pair.instructed:13s} {pair.episodes:8d} {pair.successes:9d} {pair.rate:7.1%}"
                f"  [{lo:.1%}, {hi:.1%}]",
                flush=True,
            )
        pairs.extend(measured)
        chances[task] = {a.name: chance_level(a.name, episodes, table(measured)) for a in BLIND_AGENTS}
    print(f"chance levels on these episodes ({cell}):")
    for task, by_agent in chances.items():
        print(f"  {task:13s} " + "  ".join(f"{name} {c:6.1%}" for name, c in by_agent.items()))
    if args.json:
        with open(args.json, "w") as f:
            rows = [dataclasses.asdict(p) for p in pairs]
            json.dump({"config": vars(args), "pairs": rows, "chance": chances}, f, indent=1)
    return 0 if pairs and all(p.episodes for p in pairs) else 1


if __name__ == "__main__":
    sys.exit(main())
