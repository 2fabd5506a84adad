"""Fixed, versioned evaluation episode lists of the external suites, mirroring `csot_bench.episodes.lists`.

One JSON file per (suite, split, level) in `csot_bench/external/lists/<version>/`, with a `MANIFEST.json` of their
SHA-256 checksums. An episode is an `ExternalEpisode` (task, native seed, scene factors with the placed
distractors): `env.reset(options={"episode": spec})` on an env of the suite made with the list's split rebuilds
it bit for bit. Drawing needs the simulators (distractors are placed around the native objects), so the lists
are drawn once and shipped; the slow test redraws them and compares. Regenerate with
`python -m csot_bench.external.lists --write` (then bump EXTERNAL_LIST_VERSION and the env ids' -vN).
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from csot_bench.episodes.store import ListStore, checksum  # noqa: F401  (checksum is part of this module's API)
from csot_bench.external.episode import ExternalEpisode
from csot_bench.factors.pools import LEVELS

EXTERNAL_LIST_VERSION = "v0"
EXTERNAL_SUITES = ("metaworld-scene", "fetch-scene")
EPISODES_PER_TASK = {"metaworld-scene": 5, "fetch-scene": 10}
LIST_SEED = 20261207
LIST_DIR = os.path.join(os.path.dirname(__file__), "lists", EXTERNAL_LIST_VERSION)


def list_name(suite: str, split: str, level: int) -> str:
    return f"{suite}_train" if split == "train" else f"{suite}_test_L{level}"


def all_lists() -> list[tuple[str, str, int]]:
    """Every (suite, split, level) that has a list: train once per suite, test at each level."""
    return [(s, "train", 0) for s in EXTERNAL_SUITES] + [(s, "test", lv) for s in EXTERNAL_SUITES for lv in LEVELS]


def episode_seeds(suite: str, split: str, level: int, task_index: int, n: int) -> list[int]:
    seq = np.random.SeedSequence([LIST_SEED, EXTERNAL_SUITES.index(suite), int(split == "test"), level, task_index])
    return [int(s % (2**31 - 1)) for s in seq.generate_state(n)]


def draw_list(suite: str, split: str, level: int, per_task: int | None = None) -> list[ExternalEpisode]:
    """Draw the list from its fixed seeds: `per_task` episodes of each of the suite's default tasks."""
    import gymnasium as gym

    from csot_bench.external.registration import EXTERNAL_SUITE_IDS

    per_task = per_task or EPISODES_PER_TASK[suite]
    env = gym.make(EXTERNAL_SUITE_IDS[suite], split=split, level=level if split == "test" else 1, obs_mode="state").unwrapped
    episodes = []
    tasks = env.DEFAULT_TASKS
    env.close()
    for t, task in enumerate(tasks):
        env = gym.make(EXTERNAL_SUITE_IDS[suite], split=split, task=task, level=level if split == "test" else 1,
                       obs_mode="state").unwrapped
        for seed in episode_seeds(suite, split, level, t, per_task):
            _, info = env.reset(seed=seed)
            episodes.append(ExternalEpisode.from_dict(info["episode_spec"]))
        env.close()
    return episodes


STORE = ListStore(LIST_DIR, ExternalEpisode.from_dict, f"external episode lists {EXTERNAL_LIST_VERSION}")


def load_list(suite: str, split: str, level: int = 0) -> list[ExternalEpisode]:
    """The released evaluation episodes of (suite, split, level); verifies the checksum."""
    name = list_name(suite, split, 0 if split == "train" else level)
    return STORE.load(name, [list_name(*x) for x in all_lists()])


def list_checksum(suite: str, split: str, level: int = 0) -> str:
    """The manifest checksum of a list (what results and leaderboard entries cite)."""
    return STORE.manifest[list_name(suite, split, 0 if split == "train" else level)]


def write_lists() -> dict[str, str]:
    return STORE.write({list_name(*x): draw_list(*x) for x in all_lists()})


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Write the external suites' evaluation episode lists.")
    parser.add_argument("--write", action="store_true", help="(re)write the JSON files and the manifest")
    if parser.parse_args().write:
        for name, digest in write_lists().items():
            print(f"{name:28s} {digest}")
