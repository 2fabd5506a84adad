"""Demo generation speed: frames per second with 1 and 2 workers, and a full dataset's time and size.

    python benchmarks/gen_speed.py                          # scene suite, experts, 50 demos per task
    python benchmarks/gen_speed.py --episodes-per-task 5    # a quick run
    PYTHONPATH=. python benchmarks/gen_speed.py --collector tests.data.fakes:RandomActionCollector  # no experts

Frames per second counts every simulated step (failed attempts included) over the wall-clock time of the
whole `csot-generate` run, worker start-up included.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time

from csot_bench.data.generate import generate
from csot_bench.data.generate_config import DEFAULT_COLLECTOR, GenerateConfig
from csot_bench.data.workers import load_collector_class


def _cpu_seconds() -> float:
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def timed_run(cfg: GenerateConfig) -> dict:
    """Generate `cfg` from scratch; return wall time, frames simulated, demos kept, file size, load average."""
    load_before = os.getloadavg()[0]
    cpu_before = _cpu_seconds()
    start = time.perf_counter()
    summary = generate(cfg, progress=False)
    wall = time.perf_counter() - start
    cpu = _cpu_seconds() - cpu_before  # this process and its (joined) workers
    frames = sum(s["frames"] for s in summary.values())
    return {
        "workers": cfg.workers,
        "seconds": wall,
        "frames": frames,
        "fps": frames / wall,
        "demos": sum(s["successes"] for s in summary.values()),
        "attempts": sum(s["attempts"] for s in summary.values()),
        "failed": sum(s["failed"] for s in summary.values()),
        "mib": os.path.getsize(cfg.out) / 2**20,
        "cpu_seconds": cpu,
        "frames_per_cpu_second": frames / cpu,
        "load_before": load_before,
        "load_after": os.getloadavg()[0],
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--suite", default="scene")
    p.add_argument("--split", default="train")
    p.add_argument("--episodes-per-task", type=int, default=50, help="demos per task of the full dataset")
    p.add_argument("--speed-episodes-per-task", type=int, default=3, help="demos per task of the 1-vs-2 runs")
    p.add_argument("--tasks", nargs="+", default=None)
    p.add_argument("--image-size", type=int, default=128)
    p.add_argument("--collector", default=DEFAULT_COLLECTOR)
    p.add_argument("--skip-full", action="store_true", help="only the 1-vs-2-worker comparison")
    p.add_argument("--json", default=None, help="also write the figures to this JSON file")
    ns = p.parse_args()
    try:
        load_collector_class(ns.collector)
    except (ImportError, AttributeError) as exc:
        print(
            f"cannot load collector {ns.collector} ({exc}); pass --collector "
            "tests.data.fakes:RandomActionCollector (with the repository root on PYTHONPATH) to time the pipeline "
            "without experts",
            file=sys.stderr,
        )
        return 2
    figures: dict = {
        "suite": ns.suite,
        "split": ns.split,
        "image_size": ns.image_size,
        "collector": ns.collector,
        "cpus": os.cpu_count(),
    }
    with tempfile.TemporaryDirectory(prefix="gen_speed_") as tmp:

        def config(name: str, n: int, workers: int) -> GenerateConfig:
            return GenerateConfig(
                suite=ns.suite,
                split=ns.split,
                episodes_per_task=n,
                out=os.path.join(tmp, name),
                workers=workers,
                tasks=ns.tasks,
                image_size=ns.image_size,
                collector=ns.collector,
            )

        runs = [timed_run(config(f"w{k}.hdf5", ns.speed_episodes_per_task, k)) for k in (1, 2)]
        for r in runs:
            print(
                f"{r['workers']} worker(s): {r['frames']} frames in {r['seconds']:.1f} s = {r['fps']:.1f} frames/s "
                f"({r['demos']} demos, {r['failed']} failed attempts; {r['cpu_seconds']:.1f} CPU-s = "
                f"{r['frames_per_cpu_second']:.1f} frames per CPU-s; load average {r['load_before']:.1f} -> "
                f"{r['load_after']:.1f} on {os.cpu_count()} CPUs)",
                flush=True,
            )
        ratio = runs[1]["fps"] / runs[0]["fps"]
        print(f"speed-up with 2 workers: {ratio:.2f}x (goal >= 1.7x)", flush=True)
        efficiency = runs[1]["frames_per_cpu_second"] / runs[0]["frames_per_cpu_second"]
        print(
            f"frames per CPU-second, 2 workers / 1: {efficiency:.2f} (1.0 = no parallel overhead; with two idle "
            f"cores the wall-clock speed-up would approach {min(2.0, 2 * efficiency):.2f}x)",
            flush=True,
        )
        figures["cpu_efficiency"] = efficiency
        if max(r["load_after"] for r in runs) > (os.cpu_count() or 1) + 0.5:
            print(
                "note: other processes were loading the CPUs; the wall-clock ratio understates the speed-up", flush=True
            )
        figures.update(speed_runs=runs, speedup=ratio)
        if not ns.skip_full:
            full = timed_run(config("full.hdf5", ns.episodes_per_task, 2))
            print(
                f"{ns.episodes_per_task} demos per task of {ns.suite}/{ns.split} with 2 workers: {full['demos']} demos, "
                f"{full['frames']} frames, {full['seconds'] / 60:.1f} min, {full['mib']:.1f} MiB "
                f"({full['mib'] * 1024 / max(full['demos'], 1):.0f} KiB per demo), {full['fps']:.1f} frames/s, "
                f"load average {full['load_before']:.1f} -> {full['load_after']:.1f}",
                flush=True,
            )
            figures["full"] = {**full, "episodes_per_task": ns.episodes_per_task}
    if ns.json:
        with open(ns.json, "w", encoding="utf-8") as fh:
            json.dump(figures, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
