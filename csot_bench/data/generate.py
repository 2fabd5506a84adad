"""`csot-generate`: parallel, resumable, success-filtered generation of a demonstration dataset.

Runs the scripted experts (`csot_bench.experts.collect.DemoCollector`) in K processes, writes each finished
attempt atomically into `OUT.parts/` (see `staging`), and once every task has N successes assembles `OUT`
(see `assemble`). Kill it at any time and run the same command again: finished attempts are kept, none is
repeated, and the final file equals that of an uninterrupted run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import os
import shutil
import sys
from collections.abc import Sequence

import h5py

from csot_bench.data import assemble, staging, workers, writer
from csot_bench.data.workers import DEFAULT_COLLECTOR
from csot_bench.suites import SUITES

logger = logging.getLogger(__name__)

def suite_ids() -> dict[str, str]:
    """Suite name -> env id, core and external suites."""
    return {name: info.env_id for name, info in SUITES.items()}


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
            self.collector = SUITES[self.suite].collector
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
        return suite_ids()[self.suite]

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


class GenerationError(RuntimeError):
    """A run that could not complete (attempt budget exhausted); its staging folder is kept for a resume."""


def generate(cfg: GenerateConfig, progress: bool = True) -> dict[str, dict]:
    """Run (or resume) a generation and assemble the dataset.

    Args:
        cfg: Run configuration.
        progress: Show a tqdm progress bar with ETA.

    Returns:
        Per-task summary `{task: {"successes", "attempts", "failed", "failures": {reason: count}, "frames"}}`
        (`frames`: steps simulated over all attempts, failed ones included).

    Raises:
        staging.ArgumentMismatchError: if an existing run or file at `cfg.out` has other content arguments.
        writer.DiskFullError: if the disk fills up (no corrupt `cfg.out` is left).
        GenerationError: if some task exhausted its attempt budget.
    """
    if cfg.tasks is None:
        tasks = workers.suite_tasks(cfg.suite, cfg.split, cfg.level)
    else:
        tasks = list(cfg.tasks)
        if cfg.collector == DEFAULT_COLLECTOR:
            valid = workers.suite_tasks(cfg.suite, cfg.split, cfg.level)
            unknown = [t for t in tasks if t not in valid]
            if unknown:
                raise ValueError(f"tasks {unknown} are not in {cfg.suite}/{cfg.split}/level {cfg.level}: {valid}")
    args = cfg.content_args(tasks)
    try:
        workers.load_collector_class(cfg.collector)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"cannot import the collector {cfg.collector!r}: {exc}") from exc
    parts_dir = cfg.out + ".parts"
    if os.path.exists(cfg.out):
        _check_existing(cfg.out, args)
        logger.info("%s is already complete with these arguments; nothing to do", cfg.out)
        shutil.rmtree(parts_dir, ignore_errors=True)  # left if a run was killed after its final rename
        return {}
    lock_fd = staging.open_staging(parts_dir, args)
    try:
        _remove_stale_temporaries(cfg.out)
        done = staging.scan(parts_dir)
        resumed = sum(len(v) for v in done.values())
        if resumed:
            logger.info("resuming %s: %d finished attempts found", parts_dir, resumed)
        selected = workers.run_attempts(cfg, tasks, parts_dir, done, progress)
        summary = _summary(tasks, done, selected)
        short = [t for t in tasks if selected.get(t) is None]
        if short:
            raise GenerationError(
                "attempt budget exhausted for "
                + ", ".join(
                    f"{t} ({summary[t]['successes']}/{cfg.episodes_per_task} successes in {summary[t]['attempts']}"
                    " attempts)"
                    for t in short
                )
                + f"; re-run with a larger --max-attempts-factor to resume from {parts_dir}"
            )
        attrs = assemble.file_attrs(
            cfg.env_id,
            cfg.env_kwargs,
            args,
            {"workers": cfg.workers, "max_attempts_factor": cfg.max_attempts_factor, "summary": summary},
        )
        assemble.assemble(cfg.out, tasks, {t: [done[t][a] for a in selected[t]] for t in tasks}, attrs)
    finally:
        os.close(lock_fd)
    shutil.rmtree(parts_dir, ignore_errors=True)
    return summary


def _remove_stale_temporaries(out: str) -> None:
    """Delete temporary final files (`.NAME.<pid>.tmp`) of a run killed while assembling (lock held)."""
    folder, name = os.path.split(os.path.abspath(out))
    for entry in os.listdir(folder):
        if entry.startswith(f".{name}.") and entry.endswith(".tmp"):
            logger.info("removing %s, left by an interrupted assembly", entry)
            os.remove(os.path.join(folder, entry))


def _check_existing(path: str, args: dict) -> None:
    with h5py.File(path, "r") as f:
        stored = json.loads(f.attrs[assemble.schema.ATTR_GENERATION_ARGS])
    diff = staging.manifest_diff(stored, args)
    if diff:
        raise staging.ArgumentMismatchError(
            f"{path} exists and was generated with other arguments: "
            + "; ".join(diff)
            + ". Choose another --out or delete the file."
        )


def _summary(tasks: Sequence[str], done: dict, selected: dict) -> dict[str, dict]:
    out = {}
    for task in tasks:
        recs = done.get(task, {}).values()
        failures: dict[str, int] = {}
        for rec in recs:
            if not rec.success:
                failures[str(rec.failure)] = failures.get(str(rec.failure), 0) + 1
        sel = selected.get(task)
        out[task] = {
            "successes": len(sel) if sel is not None else sum(r.success for r in recs),
            "attempts": len(recs),
            "failed": sum(not r.success for r in recs),
            "failures": failures,
            "frames": sum(r.frames for r in recs),
        }
    return out


def build_parser() -> argparse.ArgumentParser:
    """Command-line parser of `csot-generate`."""
    p = argparse.ArgumentParser(prog="csot-generate", description=__doc__.splitlines()[0])
    p.add_argument("--suite", required=True, choices=sorted(SUITES))
    p.add_argument("--split", required=True, choices=["train", "test"])
    p.add_argument("--episodes-per-task", type=int, required=True, help="successful demos per task (N)")
    p.add_argument("--out", required=True, help="output HDF5 path")
    p.add_argument("--workers", type=int, default=1, help="worker processes (0: in this process)")
    p.add_argument("--level", type=int, default=2, choices=[1, 2, 3], help="shift severity (default 2)")
    p.add_argument("--seed", type=int, default=0, help="base seed")
    p.add_argument("--tasks", nargs="+", default=None, help="subset of the suite's tasks")
    p.add_argument("--image-size", type=int, default=128)
    p.add_argument("--cameras", nargs="+", default=["agentview", "wrist"])
    p.add_argument("--depth", action="store_true", help="also store depth and camera parameters")
    p.add_argument("--max-attempts-factor", type=float, default=3.0, help="attempt budget per task, times N")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--collector", default=DEFAULT_COLLECTOR, help=argparse.SUPPRESS)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `csot-generate`; returns the exit status."""
    ns = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        cfg = GenerateConfig(
            suite=ns.suite,
            split=ns.split,
            episodes_per_task=ns.episodes_per_task,
            out=ns.out,
            workers=ns.workers,
            level=ns.level,
            seed=ns.seed,
            tasks=ns.tasks,
            image_size=ns.image_size,
            cameras=tuple(ns.cameras),
            depth=ns.depth,
            max_attempts_factor=ns.max_attempts_factor,
            collector=ns.collector,
        )
        summary = generate(cfg, progress=not ns.no_progress)
    except KeyboardInterrupt:
        print(f"csot-generate: interrupted; run the same command again to resume from {ns.out}.parts", file=sys.stderr)
        return 130
    except (ValueError, RuntimeError, writer.DiskFullError) as exc:
        print(f"csot-generate: error: {exc}", file=sys.stderr)
        return 2 if isinstance(exc, (ValueError, writer.DiskFullError)) else 1
    if summary:
        print(f"{'task':32s} {'kept':>5s} {'attempts':>8s} {'failed':>6s}  failure reasons")
        for task, s in summary.items():
            reasons = ", ".join(f"{k} x{v}" for k, v in sorted(s["failures"].items()))
            print(f"{task:32s} {s['successes']:5d} {s['attempts']:8d} {s['failed']:6d}  {reasons}")
        print(
            f"wrote {cfg.out}: {sum(s['successes'] for s in summary.values())} demos; "
            f"{sum(s['failed'] for s in summary.values())} failed attempts"
        )
    else:
        print(f"{cfg.out} is already complete; nothing to do")
    return 0


if __name__ == "__main__":
    sys.exit(main())
