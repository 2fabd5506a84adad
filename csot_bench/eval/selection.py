"""Which episodes a run plays: the fixed lists, N of each spread evenly over it, and the shard's share of them."""

from __future__ import annotations

from dataclasses import dataclass

from csot_bench.episodes.lists import all_lists, list_checksum, list_name, load_list
from csot_bench.spec import EpisodeSpec


@dataclass(frozen=True)
class EpisodeRef:
    """One episode of a fixed list; its identity is `id` = '<list name>/<index>'."""

    list_name: str
    index: int
    suite: str
    split: str
    level: int
    spec: EpisodeSpec

    @property
    def id(self) -> str:
        return f"{self.list_name}/{self.index:04d}"


def selected_lists(suite: str, split: str) -> list[tuple[str, str, int]]:
    """(suite, split, level) of every list the run covers, in `all_lists()` order; suite `all` is the core suites."""
    candidates = all_lists(external=False) if suite == "all" else all_lists()
    return [x for x in candidates if suite in ("all", x[0]) and split in ("all", x[1])]


def stride_indices(length: int, episodes: int | None) -> list[int]:
    """Positions of the `episodes` played from a list of `length`: every one when `episodes` is None or not
    below `length`, else `floor(k * length / episodes)` for k = 0..episodes-1 (every length/episodes-th episode,
    starting with the first). The lists are sorted by task, so this spreads a quick run over all of a list's tasks;
    it is deterministic and the same N always gives the same episodes."""
    if not episodes or episodes >= length:
        return list(range(length))
    return [k * length // episodes for k in range(episodes)]


def select_episodes(
    suite: str, split: str, episodes: int | None = None, shard: tuple[int, int] = (0, 1)
) -> list[EpisodeRef]:
    """The episodes of the selected lists (`episodes` of each, spread by `stride_indices`; an episode keeps its
    index in its list), then every n-th from position i."""
    refs = []
    for s, sp, lv in selected_lists(suite, split):
        specs = load_list(s, sp, lv)
        for index in stride_indices(len(specs), episodes):
            refs.append(EpisodeRef(list_name(s, sp, lv), index, s, sp, lv, specs[index]))
    i, n = shard
    return refs[i::n]


def list_checksums(suite: str, split: str) -> dict[str, str]:
    """list name -> checksum of the list's episodes as loaded now (verified against the manifest)."""
    return {list_name(*x): list_checksum(*x) for x in selected_lists(suite, split)}
