"""Fixed, versioned evaluation episode lists of every suite, so every agent is scored on the same episodes.

Each suite's lists are in its store (`Suite.store`): one JSON file per (suite, split, level) with a
`MANIFEST.json` of their SHA-256 checksums, in `csot_bench/episodes/lists/<version>/` for the core suites and in
`csot_bench/external/lists/<version>/` for the external ones. They are drawn once from fixed seeds
(`Suite.list_seed`); a test regenerates them and fails if the sampler, the pools or a simulator changed under a
released version (then bump the version and the env ids' -vN). A core episode is an `EpisodeSpec` drawn by the
sampler; an external one is an `ExternalEpisode` drawn by resetting the suite's env (its distractors are placed
around the simulator's own objects), which `env.reset(options={"episode": spec})` on an env of the suite made
with the list's split rebuilds bit for bit. Regenerate with `python -m csot_bench.episodes.lists --write`
(core suites) or `--write --external`.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from csot_bench.episodes.store import checksum  # noqa: F401  (checksum is part of this module's API)
from csot_bench.factors.pools import LEVELS
from csot_bench.suites import Suite, get_suite, suite_names

EPISODE_LIST_VERSION = "v3"
"""Version of the core suites' lists (what results and leaderboard entries cite)."""
LIST_DIR = os.path.join(os.path.dirname(__file__), "lists", EPISODE_LIST_VERSION)
"""Folder of the core suites' lists."""


def list_name(suite: str, split: str, level: int) -> str:
    return f"{suite}_train" if split == "train" else f"{suite}_test_L{level}"


def all_lists(external: bool | None = None) -> list[tuple[str, str, int]]:
    """Every (suite, split, level) that has a list: train once per suite, test at each level; `external` as in
    `csot_bench.suites.suite_names`."""
    names = suite_names(external)
    return [(s, "train", 0) for s in names] + [(s, "test", lv) for s in names for lv in LEVELS]


def _names_in_store(entry: Suite) -> list[str]:
    return [list_name(*x) for x in all_lists() if get_suite(x[0]).store is entry.store]


def load_list(suite: str, split: str, level: int = 0) -> list:
    """The released evaluation episodes of (suite, split, level); verifies the checksum."""
    entry = get_suite(suite)
    return entry.store.load(list_name(suite, split, 0 if split == "train" else level), _names_in_store(entry))


def list_checksum(suite: str, split: str, level: int = 0) -> str:
    """The manifest checksum of a list (what results and leaderboard entries cite)."""
    return get_suite(suite).store.manifest[list_name(suite, split, 0 if split == "train" else level)]


def draw_list(suite: str, split: str, level: int, per_task: int | None = None) -> list:
    """Draw the list from its fixed seeds: `per_task` (default: `Suite.list_episodes_per_task`) episodes of every
    task the split has."""
    entry = get_suite(suite)
    per_task = entry.list_episodes_per_task(split, level) if per_task is None else per_task
    draw_level = level if split == "test" else 1
    if entry.external:
        return _draw_on_env(entry, split, level, draw_level, per_task)
    from csot_bench.episodes.sampler import sample_episode

    episodes = []
    for t, task in enumerate(entry.tasks(split, draw_level)):
        rng = np.random.default_rng([*entry.list_seed, int(split == "test"), level, t])
        for i in range(per_task):
            episodes.append(sample_episode(rng, suite, split, draw_level, task, seed=i))
    return episodes


def _draw_on_env(entry: Suite, split: str, level: int, draw_level: int, per_task: int) -> list:
    """An external suite's list: its env, one per task, reset with fixed seeds; a seed whose native scene is
    already solved after one step of holding still is skipped (no listed episode scores without acting)."""
    import gymnasium as gym

    episodes = []
    for t, task in enumerate(entry.tasks(split, draw_level)):
        env = gym.make(entry.env_id, split=split, task=task, level=draw_level, obs_mode="state").unwrapped
        seq = np.random.SeedSequence([*entry.list_seed, int(split == "test"), level, t])
        kept = 0
        for seed in [int(s % (2**31 - 1)) for s in seq.generate_state(4 * per_task)]:
            _, info = env.reset(seed=seed)
            spec = info["episode_spec"]
            if env.step(np.zeros(env.action_space.shape, env.action_space.dtype))[4]["success"]:
                continue  # the native scene already satisfies the goal: holding still would score it
            episodes.append(entry.store.parse(spec))
            kept += 1
            if kept == per_task:
                break
        else:
            raise RuntimeError(f"{entry.name} {split} L{level} {task}: fewer than {per_task} episodes not solved at reset")
        env.close()
    return episodes


def write_lists(external: bool = False) -> dict[str, str]:
    """Draw and write every list of the core (or the external) suites with their manifests; name -> checksum."""
    lists = all_lists(external)
    manifest: dict[str, str] = {}
    for store in dict.fromkeys(get_suite(s).store for s in suite_names(external)):  # each store once, in order
        manifest.update(store.write({list_name(*x): draw_list(*x) for x in lists if get_suite(x[0]).store is store}))
    return manifest


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Write the evaluation episode lists of the current version.")
    parser.add_argument("--write", action="store_true", help="(re)write the JSON files and the manifest")
    parser.add_argument("--external", action="store_true", help="the external suites' lists (needs their simulators)")
    args = parser.parse_args()
    if args.write:
        for name, digest in write_lists(args.external).items():
            print(f"{name:{28 if args.external else 22}s} {digest}")
