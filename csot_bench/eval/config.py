"""EvalConfig: the resolved configuration of one evaluation run, saved as `config.json` beside the results."""

from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass, field
from typing import Any

from csot_bench.episodes.lists import EPISODE_LIST_VERSION
from csot_bench.labels import CAMERAS
from csot_bench.suites import suite_names

SUITE_CHOICES = (*suite_names(), "all")
"""`all` is the four core suites; the external ones (other simulators, native actions) are asked for by name."""
SPLIT_CHOICES = ("train", "test", "all")

RUNTIME_FIELDS = ("num_envs", "video", "video_episodes", "out", "progress")
"""Fields that do not change any result: a resume may change them."""
HARNESS_FIELDS = ("checkpoint_hash", "list_checksums", "episode_list_version")
"""Fields the harness fills in (not options of `csot-eval`)."""


def parse_shard(text: str) -> tuple[int, int]:
    """'i/n' -> (i, n) with 0 <= i < n."""
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError as exc:
        raise ValueError(f"shard must be 'i/n' with integers, got {text!r}") from exc
    if not 0 <= i < n:
        raise ValueError(f"shard {text!r} needs 0 <= i < n")
    return i, n


@dataclass
class EvalConfig:
    """Everything that determines an evaluation's results (and a few runtime knobs, RUNTIME_FIELDS)."""

    agent: str
    """Agent name (`csot-eval --list-agents`)."""
    checkpoint: str | None = None
    """Directory or file of the agent's weights; None for agents that need none."""
    checkpoint_hash: str | None = None
    """sha256 over the checkpoint's weight files (filled in by the harness)."""
    list_checksums: dict[str, str] = field(default_factory=dict)
    """list name -> sha256 of the episodes actually played (filled in by the harness when the run starts)."""
    agent_kwargs: dict[str, Any] = field(default_factory=dict)
    """Extra keyword arguments of the agent's factory."""
    suite: str = field(default="all", metadata={"choices": SUITE_CHOICES})
    """Suite whose episode lists are played; all = the four core suites (scene, object, task, compound), an
    external suite is asked for by name."""
    split: str = field(default="all", metadata={"choices": SPLIT_CHOICES})
    """train, test or all (test = every level 1-3)."""
    episodes: int | None = None
    """N episodes of each list, spread over it: every len/N-th (positions floor(k * len / N), k = 0..N-1), so a
    quick run sees every task of a list sorted by task; deterministic. None = the whole list."""
    seed: int = 0
    """Seed of the agent's randomness (the episodes themselves are fixed)."""
    shard: tuple[int, int] = (0, 1)
    """(i, n): this run plays the episodes whose position in the selection is i modulo n."""
    image_size: int = 128
    """Square image size of rendered observations."""
    cameras: tuple[str, ...] = field(default=("agentview", "wrist"), metadata={"choices": CAMERAS, "metavar": "CAMERA"})
    """Cameras rendered for image agents."""
    episode_list_version: str = EPISODE_LIST_VERSION
    """Version of the fixed episode lists."""
    num_envs: int = 1
    """Worker processes (1 = in this process)."""
    video: bool = False
    """Write MP4 rollouts of the first `video_episodes` episodes of each list."""
    video_episodes: int = 2
    """Videos per list when `video` is on."""
    out: str = "eval_out"
    """Output directory."""
    progress: bool = True
    """Show a tqdm progress bar."""

    def __post_init__(self):
        self.shard = tuple(self.shard)
        self.cameras = tuple(self.cameras)
        if self.suite not in SUITE_CHOICES:
            raise ValueError(f"suite {self.suite!r} is not one of {list(SUITE_CHOICES)}")
        if self.split not in SPLIT_CHOICES:
            raise ValueError(f"split {self.split!r} is not one of {list(SPLIT_CHOICES)}")
        if self.episodes is not None and (not isinstance(self.episodes, int) or self.episodes < 1):
            raise ValueError(f"episodes must be a positive int or None, got {self.episodes!r}")
        if not isinstance(self.num_envs, int) or self.num_envs < 1:
            raise ValueError(f"num_envs must be a positive int, got {self.num_envs!r}")
        if len(self.shard) != 2 or not 0 <= self.shard[0] < self.shard[1]:
            raise ValueError(f"shard must be (i, n) with 0 <= i < n, got {self.shard!r}")
        if not isinstance(self.image_size, int) or not 16 <= self.image_size <= 1024:
            raise ValueError(f"image_size must be an int in [16, 1024], got {self.image_size!r}")
        bad = [c for c in self.cameras if c not in CAMERAS]
        if bad or not self.cameras:
            raise ValueError(f"cameras {list(self.cameras)} must be a non-empty subset of {list(CAMERAS)}")
        if self.video_episodes < 0:
            raise ValueError(f"video_episodes must be >= 0, got {self.video_episodes!r}")
        if self.episode_list_version != EPISODE_LIST_VERSION:
            raise ValueError(
                f"episode_list_version {self.episode_list_version!r} is not this package's {EPISODE_LIST_VERSION!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["shard"], d["cameras"] = list(self.shard), list(self.cameras)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> EvalConfig:
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown EvalConfig fields {sorted(unknown)}")
        return cls(**d)

    def result_fields(self) -> dict[str, Any]:
        """The fields that determine results (everything but RUNTIME_FIELDS)."""
        return {k: v for k, v in self.to_dict().items() if k not in RUNTIME_FIELDS}

    def differences(self, other: EvalConfig, ignore: tuple[str, ...] = ()) -> list[str]:
        """'field: mine != theirs' for each result field that differs."""
        a, b = self.result_fields(), other.result_fields()
        return [f"{k}: {b[k]!r} (existing) != {a[k]!r} (now)" for k in a if k not in ignore and a[k] != b[k]]


def save_config(cfg: EvalConfig, path: str) -> None:
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(cfg.to_dict(), f, indent=1, sort_keys=True)
    os.replace(tmp, path)


def load_config(path: str) -> EvalConfig:
    with open(path) as f:
        return EvalConfig.from_dict(json.load(f))
