"""A folder of released episode lists: one JSON file per list and a MANIFEST.json of their SHA-256 checksums.

Each suite has one (`csot_bench.suites.Suite.store`): the core suites share one folder, the external suites
another; `csot_bench.episodes.lists` reads and writes them.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from collections.abc import Callable, Iterable


def checksum(episodes: Iterable) -> str:
    """SHA-256 of the episodes' canonical JSON (each episode has `to_dict()`)."""
    payload = json.dumps([e.to_dict() for e in episodes], sort_keys=True).encode()
    return hashlib.sha256(payload).hexdigest()


class ListStore:
    """Reads and writes the lists of one folder; `parse` turns a stored dict back into an episode."""

    def __init__(self, folder: str, parse: Callable[[dict], object], label: str):
        self.folder, self.parse, self.label = folder, parse, label

    @functools.cached_property
    def manifest(self) -> dict[str, str]:
        path = os.path.join(self.folder, "MANIFEST.json")
        if not os.path.exists(path):
            raise FileNotFoundError(f"{self.label} are missing: {path}")
        with open(path) as f:
            return json.load(f)

    def load(self, name: str, valid: list[str]) -> list:
        """The episodes of list `name`, verified against the manifest; ValueError naming the valid lists."""
        path = os.path.join(self.folder, f"{name}.json")
        if not os.path.exists(path):
            raise ValueError(f"no episode list {name!r}; valid: {valid}")
        with open(path) as f:
            episodes = [self.parse(d) for d in json.load(f)]
        expected, actual = self.manifest[name], checksum(episodes)
        if actual != expected:
            raise ValueError(
                f"episode list {path} has checksum {actual}, the manifest says {expected}: the file was changed"
            )
        return episodes

    def write(self, lists: dict[str, list]) -> dict[str, str]:
        """Write every list and the manifest; return name -> checksum."""
        os.makedirs(self.folder, exist_ok=True)
        manifest = {}
        for name, episodes in lists.items():
            with open(os.path.join(self.folder, f"{name}.json"), "w") as f:
                json.dump([e.to_dict() for e in episodes], f, sort_keys=True, indent=0)
            manifest[name] = checksum(episodes)
        with open(os.path.join(self.folder, "MANIFEST.json"), "w") as f:
            json.dump(manifest, f, sort_keys=True, indent=1)
        self.__dict__.pop("manifest", None)
        return manifest
