"""`csot-data`: look at a generated dataset.

- `csot-data info PATH [PATH ...] [--verify]`: demos and frames per task, split and factor value (factors
  are counted generically from the episode specs: every top-level scalar field, and the scalar fields of
  nested dicts such as `scene` and of lists of dicts such as `objects`). `--verify` also reads every dataset
  of every demo, images included, and prints per demo the frames and datasets read and the stored checksums
  matched (`integrity.verify_file`); a mismatch names the demo and the dataset key, and the exit status is 1.
- `csot-data show PATH --demo N [--out FILE.png|FILE.mp4] [--frames K]`: the views of one demo with their
  label masks overlaid in fixed colours, and a legend.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import sys
from collections.abc import Iterator, Sequence
from typing import Any

import h5py
import numpy as np

from csot_bench.cliargs import ArgumentParser, UsageError, run_command
from csot_bench.data import schema
from csot_bench.data.integrity import verify_file
from csot_bench.data.reader import DemoFileError, DemoReader

_SKIPPED_FIELDS = {"seed"}
_MAX_VALUES = 30


def spec_factors(spec: Any, prefix: str = "", depth: int = 0) -> Iterator[tuple[str, Any]]:
    """(field path, value) of every scalar factor of an episode spec, e.g. `scene.table`, `objects[].colour`."""
    if isinstance(spec, dict):
        for key, value in spec.items():
            if depth == 0 and key in _SKIPPED_FIELDS:
                continue
            yield from spec_factors(value, f"{prefix}{key}" if not prefix else f"{prefix}.{key}", depth + 1)
    elif isinstance(spec, list):
        if depth < 4:
            for item in spec:
                yield from spec_factors(item, f"{prefix}[]", depth + 1)
    elif isinstance(spec, (str, int, float, bool)) or spec is None:
        yield prefix, spec


def _format_counts(values: list) -> str:
    if all(isinstance(v, float) for v in values):
        return f"{len(set(values))} distinct, range [{min(values):.4g}, {max(values):.4g}]"
    counts = collections.Counter(json.dumps(v) if not isinstance(v, str) else v for v in values)
    if len(counts) > _MAX_VALUES or len(counts) == len(values) > 5:  # free text (instructions): examples
        examples = "; ".join(k for k, _ in counts.most_common(3))
        return f"{len(counts)} distinct, e.g. {examples}"
    return ", ".join(f"{k} x{n}" for k, n in counts.most_common())


def verify_report(paths: Sequence[str]) -> tuple[str, bool]:
    """(the text of `csot-data info --verify`'s verification section, whether every demo verified)."""
    lines, bad, total = [], [], 0
    for path in paths:
        results = verify_file(path)
        lines.append(f"verify {path}:")
        for r in results:
            lines.append(("  " if r.ok else "  FAILED ") + r.summary())
            if not r.ok:
                bad.append(f"{r.demo} ({', '.join(k for k, _ in r.errors)})")
        total += len(results)
    if bad:
        lines.append(
            f"verification FAILED: {len(bad)}/{total} demos unreadable or with checksum mismatches: {', '.join(bad)}"
        )
    else:
        lines.append(f"verified {total} demos: every dataset read in full (images included), stored checksums matched")
    return "\n".join(lines), not bad


def info(paths: Sequence[str], verify: bool = False) -> str:
    """The text report of `csot-data info` (with `verify`, followed by `verify_report`'s section)."""
    reader = DemoReader(paths)
    lines = []
    splits: collections.Counter = collections.Counter()
    for path in reader.paths:
        with h5py.File(path, "r") as f:
            attrs = dict(f.attrs)
        kwargs = json.loads(attrs.get(schema.ATTR_ENV_KWARGS, "{}"))
        size = os.path.getsize(path) / 2**20
        mine = [d for d in reader.demos if d.path == path]
        splits[str(kwargs.get("split"))] += len(mine)
        lines += [
            f"{path}  ({size:.1f} MiB)",
            f"  env {attrs.get(schema.ATTR_ENV_ID)}  {json.dumps(kwargs, sort_keys=True)}",
            f"  csot-bench {attrs.get(schema.ATTR_PACKAGE_VERSION)}, created {attrs.get(schema.ATTR_CREATED)}",
            f"  generation args {attrs.get(schema.ATTR_GENERATION_ARGS)}",
        ]
    frames = sum(d.num_samples for d in reader.demos)
    lines.append(f"demos {len(reader.demos)}, frames {frames}, obs keys {', '.join(reader.obs_keys)}")
    lines.append("per split: " + ", ".join(f"{k} {n}" for k, n in sorted(splits.items())))
    lines.append(f"{'task':32s} {'demos':>6s} {'frames':>8s} {'mean T':>7s}")
    per_task: dict[str, list[int]] = collections.defaultdict(list)
    for d in reader.demos:
        per_task[d.task].append(d.num_samples)
    for task, lengths in per_task.items():
        lines.append(f"{task:32s} {len(lengths):6d} {sum(lengths):8d} {np.mean(lengths):7.1f}")
    factors: dict[str, list] = collections.defaultdict(list)
    for d in reader.demos:
        for field, value in spec_factors(d.spec):
            factors[field].append(value)
    lines.append("factors (from the episode specs):")
    for field in sorted(factors):
        lines.append(f"  {field}: {_format_counts(factors[field])}")
    if reader.stats:
        for key, st in reader.stats.items():
            lines.append(
                f"stats {key}: q01 {np.round(st['q01'].astype(float), 3).tolist()}  q99 {np.round(st['q99'].astype(float), 3).tolist()}"
            )
    reader.close()
    if verify:
        lines.append(verify_report(reader.paths)[0])
    return "\n".join(lines)


def show(path: str, demo: int, out: str | None = None, num_frames: int = 8, fps: int = 10) -> str:
    """Write a PNG strip (or an MP4 when `out` ends in .mp4) of one demo's views with masks overlaid."""
    from csot_bench.data import viz

    with DemoReader([path]) as reader:
        if not 0 <= demo < len(reader.demos):
            raise IndexError(
                f"{path} has {len(reader.demos)} demos (indices 0 to {len(reader.demos) - 1}); "
                f"--demo {demo} is out of range"
            )
        ref = reader.demos[demo]
        cameras = [k[: -len("_rgb")] for k in reader.obs_keys if k.endswith("_rgb")]
        keys = [k for c in cameras for k in (f"{c}_rgb", f"{c}_mask")]
        obs = reader.read_demo(demo, keys)
    out = out or f"{os.path.splitext(path)[0]}_{ref.key}.png"
    title = f"{ref.key}  {ref.task}: {ref.instruction}"
    if out.endswith(".mp4"):
        import imageio.v2 as imageio

        with imageio.get_writer(out, fps=fps, codec="libx264", quality=8) as w:
            for t in range(ref.num_samples):
                w.append_data(viz.video_frame(obs, cameras, t, title))
    else:
        frames = np.unique(np.linspace(0, ref.num_samples - 1, min(num_frames, ref.num_samples)).round().astype(int))
        viz.strip(obs, cameras, frames.tolist(), title).save(out)
    return out


def build_parser() -> argparse.ArgumentParser:
    """Command-line parser of `csot-data` and its subcommands."""
    p = ArgumentParser(prog="csot-data", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, title="subcommands", metavar="COMMAND")
    pi = sub.add_parser(
        "info",
        help="counts per task, split and factor",
        description="Demos and frames per task, split and factor value of one or more dataset files.",
    )
    pi.add_argument("paths", nargs="+", metavar="PATH", help="dataset file (HDF5, as written by csot-generate)")
    pi.add_argument(
        "--verify",
        action="store_true",
        help="read every frame (checksums included); print what was verified per demo, exit 1 on a mismatch",
    )
    ps = sub.add_parser(
        "show",
        help="PNG strip or MP4 of one demo with masks overlaid",
        description="The views of one demo with their label masks overlaid in fixed colours, and a legend.",
    )
    ps.add_argument("path", help="dataset file (HDF5, as written by csot-generate)")
    ps.add_argument("--demo", type=int, required=True, help="demo index (0-based position in the file)")
    ps.add_argument("--out", default=None, help="FILE.png or FILE.mp4 (default: PATH_demo_N.png beside PATH)")
    ps.add_argument("--frames", type=int, default=8, help="frames in a PNG strip")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `csot-data`; returns the exit status (2: a user error, printed as one line)."""
    parser = build_parser()

    def run_info(ns: argparse.Namespace) -> int:
        print(info(ns.paths))
        if not ns.verify:
            return 0
        text, ok = verify_report(ns.paths)
        print(text)
        return 0 if ok else 1

    def run_show(ns: argparse.Namespace) -> None:
        if ns.frames < 1:
            raise UsageError(f"--frames must be >= 1, got {ns.frames}")
        print(f"wrote {show(ns.path, ns.demo, ns.out, ns.frames)}")

    def run() -> int:
        ns = parser.parse_args(argv)
        fn = run_info if ns.command == "info" else run_show
        return run_command(f"csot-data {ns.command}", lambda: fn(ns), errors=(DemoFileError, OSError, IndexError))

    return run_command("csot-data", run)


if __name__ == "__main__":
    sys.exit(main())
