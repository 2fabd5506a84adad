"""Fixed, versioned evaluation episode lists, so every agent is scored on the same episodes.

The lists live as JSON in `csot_bench/episodes/lists/<version>/`, one file per (suite, split, level), with a
`MANIFEST.json` of their SHA-256 checksums. They are drawn once with fixed seeds; a test regenerates them and
fails if the sampler or the pools changed under a released version (then bump EPISODE_LIST_VERSION and the env
ids' -vN). Regenerate with `python -m csot_bench.episodes.lists --write`.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from csot_bench.episodes.sampler import SUITES, sample_episode, suite_tasks
from csot_bench.episodes.spec import EpisodeSpec
from csot_bench.episodes.store import ListStore, checksum  # noqa: F401  (checksum is part of this module's API)
from csot_bench.factors.pools import LEVELS

EPISODE_LIST_VERSION = "v0"
EPISODES_PER_TASK = 10
LIST_SEED = 20261212
LIST_DIR = os.path.join(os.path.dirname(__file__), "lists", EPISODE_LIST_VERSION)


def list_name(suite: str, split: str, level: int) -> str:
    return f"{suite}_train" if split == "train" else f"{suite}_test_L{level}"


def all_lists() -> list[tuple[str, str, int]]:
    """Every (suite, split, level) that has a list: train once per suite, test at each level."""
    return [(s, "train", 0) for s in SUITES] + [(s, "test", lv) for s in SUITES for lv in LEVELS]


def draw_list(suite: str, split: str, level: int, per_task: int = EPISODES_PER_TASK) -> list[EpisodeSpec]:
    """Draw the list from its fixed seed: `per_task` episodes of every task the split has."""
    episodes = []
    draw_level = level if split == "test" else 1
    for t, task in enumerate(suite_tasks(suite, split, draw_level)):
        rng = np.random.default_rng([LIST_SEED, SUITES.index(suite), int(split == "test"), level, t])
        for i in range(per_task):
            episodes.append(sample_episode(rng, suite, split, draw_level, task, seed=i))
    return episodes


STORE = ListStore(LIST_DIR, EpisodeSpec.from_dict, f"episode lists {EPISODE_LIST_VERSION}")


def load_list(suite: str, split: str, level: int = 0) -> list[EpisodeSpec]:
    """The released evaluation episodes of (suite, split, level); verifies the checksum."""
    name = list_name(suite, split, 0 if split == "train" else level)
    return STORE.load(name, [list_name(*x) for x in all_lists()])


def list_checksum(suite: str, split: str, level: int = 0) -> str:
    """The manifest checksum of a list (what results and leaderboard entries cite)."""
    return STORE.manifest[list_name(suite, split, 0 if split == "train" else level)]


def write_lists() -> dict[str, str]:
    return STORE.write({list_name(*x): draw_list(*x) for x in all_lists()})


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Write the evaluation episode lists of the current version.")
    parser.add_argument("--write", action="store_true", help="(re)write the JSON files and the manifest")
    args = parser.parse_args()
    if args.write:
        for name, digest in write_lists().items():
            print(f"{name:22s} {digest}")
