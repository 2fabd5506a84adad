"""`csot-generate`: parallel, resumable, success-filtered generation of a demonstration dataset.

Runs the scripted experts (`csot_bench.experts.collect.DemoCollector`) in K processes, writes each finished
attempt atomically into `OUT.parts/` (see `staging`), and once every task has N successes assembles `OUT`
(see `assemble`). Kill it at any time and run the same command again: finished attempts are kept, none is
repeated, and the final file equals that of an uninterrupted run.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shutil
import sys
from collections.abc import Sequence

import h5py

from csot_bench.cliargs import ArgumentParser, add_dataclass_arguments, dataclass_from_args, run_command
from csot_bench.data import assemble, integrity, staging, workers, writer
from csot_bench.data.generate_config import DEFAULT_COLLECTOR, GenerateConfig
from csot_bench.suites import SUITES, get_suite

logger = logging.getLogger(__name__)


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
        tasks = list(get_suite(cfg.suite).tasks(cfg.split, cfg.level))
    else:
        tasks = list(cfg.tasks)
        if cfg.collector == DEFAULT_COLLECTOR:
            valid = list(get_suite(cfg.suite).tasks(cfg.split, cfg.level))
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
    try:
        f = h5py.File(path, "r")
    except (OSError, ValueError) as exc:
        reason = integrity.explain_open_error(path, exc)[1]
        raise ValueError(
            f"{path} exists and is not a readable dataset: {reason}. Choose another --out or delete it."
        ) from exc
    with f:
        try:
            stored = json.loads(f.attrs[assemble.schema.ATTR_GENERATION_ARGS])
        except (KeyError, OSError, ValueError, TypeError) as exc:
            raise ValueError(
                f"{path} exists and is not a csot-generate dataset (no readable generation arguments: {exc!r}). "
                "Choose another --out or delete the file."
            ) from exc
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
    """Command-line parser of `csot-generate` (GenerateConfig's fields are its options)."""
    p = ArgumentParser(prog="csot-generate", description=__doc__)
    add_dataclass_arguments(
        p,
        GenerateConfig,
        skip=("collector",),
        required=("suite", "split", "episodes_per_task", "out"),
        choices={"suite": sorted(SUITES), "split": ("train", "test"), "level": (1, 2, 3)},
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--collector", default=DEFAULT_COLLECTOR, help=argparse.SUPPRESS)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `csot-generate`; returns the exit status (2: a user error, printed as one line; 1: the run
    could not complete)."""
    parser = build_parser()

    def run() -> int:
        ns = parser.parse_args(argv)
        logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
        cfg = dataclass_from_args(GenerateConfig, ns)
        try:
            summary = generate(cfg, progress=not ns.no_progress)
        except KeyboardInterrupt:
            print(
                f"csot-generate: interrupted; run the same command again to resume from {cfg.out}.parts",
                file=sys.stderr,
            )
            return 130
        except RuntimeError as exc:  # the attempt budget ran out, or another run holds the staging folder
            print(f"csot-generate: {exc}", file=sys.stderr)
            return 1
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

    return run_command("csot-generate", run, errors=(writer.DiskFullError, OSError))


if __name__ == "__main__":
    sys.exit(main())
