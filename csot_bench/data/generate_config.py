"""GenerateConfig: the arguments of one dataset generation run (`csot-generate`)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from csot_bench.suites import SUITES, get_suite

DEFAULT_COLLECTOR = "csot_bench.experts.collect:DemoCollector"
"""The `collector` value that stands for each suite's own expert collector (`Suite.collector`)."""


@dataclasses.dataclass
class GenerateConfig:
    """Arguments of one dataset generation run."""

    suite: str
    """Benchmark suite: scene, object, task or compound."""
    split: str
    """Episode split: train or test."""
    episodes_per_task: int
    """Successful demos kept per task (N)."""
    out: str
    """Path of the final HDF5 file; `OUT.parts/` is the staging folder while it runs."""
    workers: int = 1
    """Worker processes (0 runs in this process, for debugging)."""
    level: int = 2
    """Severity of the distribution shift (1, 2 or 3; the env's default is 2)."""
    seed: int = 0
    """Base seed; attempt a of task t uses `staging.episode_seed(seed, t, a)`."""
    tasks: tuple[str, ...] | None = None
    """Tasks to generate (default: every task of the suite)."""
    image_size: int = 128
    """Side of the rendered camera images in pixels."""
    cameras: tuple[str, ...] = ("agentview", "wrist")
    """Cameras rendered and stored."""
    depth: bool = False
    """Also store depth and camera parameters (env obs_mode="rgbd")."""
    max_attempts_factor: float = 3.0
    """At most ceil(factor * N) attempts per task before giving up on it."""
    collector: str = DEFAULT_COLLECTOR
    """`module:Class` of the demo collector (tests inject a fake one)."""

    def __post_init__(self) -> None:
        if self.suite not in SUITES:
            raise ValueError(f"suite must be one of {sorted(SUITES)}, got {self.suite!r}")
        if self.collector == DEFAULT_COLLECTOR:  # each suite has its own expert collector
            self.collector = get_suite(self.suite).collector
        if self.split not in ("train", "test"):
            raise ValueError(f"split must be 'train' or 'test', got {self.split!r}")
        if self.episodes_per_task < 1:
            raise ValueError(f"episodes_per_task must be >= 1, got {self.episodes_per_task}")
        if self.workers < 0:
            raise ValueError(f"workers must be >= 0, got {self.workers}")
        if self.level not in (1, 2, 3):
            raise ValueError(f"level must be 1, 2 or 3, got {self.level}")
        if self.image_size < 8:
            raise ValueError(f"image_size must be >= 8, got {self.image_size}")
        if not self.cameras:
            raise ValueError("cameras must name at least one camera, got none")
        if self.max_attempts_factor < 1.0:
            raise ValueError(f"max_attempts_factor must be >= 1, got {self.max_attempts_factor}")
        if ":" not in self.collector:
            raise ValueError(f"collector must be 'module:Class', got {self.collector!r}")
        if self.tasks is not None:
            self.tasks = tuple(self.tasks)
            if not self.tasks or len(set(self.tasks)) != len(self.tasks):
                raise ValueError(f"tasks must be a non-empty list without repeats, got {list(self.tasks)}")
        self.cameras = tuple(self.cameras)

    @property
    def env_id(self) -> str:
        """Env id of the suite."""
        return get_suite(self.suite).env_id

    @property
    def env_kwargs(self) -> dict:
        """Keyword arguments of `gymnasium.make` for the collector's env (JSON-serialisable)."""
        return {
            "split": self.split,
            "level": self.level,
            "image_size": self.image_size,
            "cameras": list(self.cameras),
            "obs_mode": "rgbd" if self.depth else "rgb",
        }

    @property
    def max_attempts(self) -> int:
        """Attempt budget per task."""
        return math.ceil(self.max_attempts_factor * self.episodes_per_task)

    def content_args(self, tasks: Sequence[str]) -> dict:
        """The arguments that determine the dataset's content (compared on resume)."""
        return {
            "suite": self.suite,
            "split": self.split,
            "episodes_per_task": self.episodes_per_task,
            "level": self.level,
            "seed": self.seed,
            "tasks": list(tasks),
            "image_size": self.image_size,
            "cameras": list(self.cameras),
            "depth": self.depth,
            "collector": self.collector,
        }
