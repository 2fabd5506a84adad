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
import functools
import hashlib
import json
import os

import numpy as np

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


def checksum(episodes: list[ExternalEpisode]) -> str:
    payload = json.dumps([e.to_dict() for e in episodes], sort_keys=True).encode()
    return hashlib.sha256(payload).hexdigest()


@functools.cache
def _manifest() -> dict[str, str]:
    path = os.path.join(LIST_DIR, "MANIFEST.json")
    if not os.path.exists(path):
        raise FileNotFoundError(f"external episode lists {EXTERNAL_LIST_VERSION} are missing: {path}")
    with open(path) as f:
        return json.load(f)


def load_list(suite: str, split: str, level: int = 0) -> list[ExternalEpisode]:
    """The released evaluation episodes of (suite, split, level); verifies the checksum."""
    if split == "train":
        level = 0
    name = list_name(suite, split, level)
    path = os.path.join(LIST_DIR, f"{name}.json")
    if not os.path.exists(path):
        raise ValueError(f"no external episode list {name!r}; valid: {[list_name(*x) for x in all_lists()]}")
    with open(path) as f:
        episodes = [ExternalEpisode.from_dict(d) for d in json.load(f)]
    expected, actual = _manifest()[name], checksum(episodes)
    if actual != expected:
        raise ValueError(f"episode list {path} has checksum {actual}, the manifest says {expected}: the file was changed")
    return episodes


def list_checksum(suite: str, split: str, level: int = 0) -> str:
    """The manifest checksum of a list (what results and leaderboard entries cite)."""
    return _manifest()[list_name(suite, split, 0 if split == "train" else level)]


def write_lists() -> dict[str, str]:
    os.makedirs(LIST_DIR, exist_ok=True)
    manifest = {}
    for suite, split, level in all_lists():
        episodes = draw_list(suite, split, level)
        name = list_name(suite, split, level)
        with open(os.path.join(LIST_DIR, f"{name}.json"), "w") as f:
            json.dump([e.to_dict() for e in episodes], f, sort_keys=True, indent=0)
        manifest[name] = checksum(episodes)
    with open(os.path.join(LIST_DIR, "MANIFEST.json"), "w") as f:
        json.dump(manifest, f, sort_keys=True, indent=1)
    return manifest


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Write the external suites' evaluation episode lists.")
    parser.add_argument("--write", action="store_true", help="(re)write the JSON files and the manifest")
    if parser.parse_args().write:
        for name, digest in write_lists().items():
            print(f"{name:28s} {digest}")
