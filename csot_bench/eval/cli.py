"""`csot-eval`: score an agent on CSOT-Bench's fixed episode lists; `csot-eval merge`: join shards.

    csot-eval --agent scripted --suite all --split all --num-envs 2 --out runs/scripted
    csot-eval --agent trirelvla --checkpoint ckpt/ --suite scene --split test --episodes 20
    csot-eval --agent random --shard 0/4 --out runs/r0   # ... shards 1/4 .. 3/4 anywhere, then
    csot-eval merge runs/r0 runs/r1 runs/r2 runs/r3 --out runs/random
    csot-eval --list-agents

Outputs in --out: config.json, results.jsonl (one line per finished episode), summary.json, summary_*.csv,
table1.txt, generalization_axes.png, generalization_levels.png, videos/*.mp4 (--video). Running the same
command again resumes: finished episodes are skipped.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from concurrent.futures.process import BrokenProcessPool

from csot_bench.agents import AgentError, list_agents
from csot_bench.eval.config import SPLIT_CHOICES, SUITE_CHOICES, EvalConfig, parse_shard
from csot_bench.eval.merge import MergeError, merge_runs
from csot_bench.eval.runner import ConfigMismatchError, run_eval
from csot_bench.eval.submit import build_submission, read_provenance, write_submission
from csot_bench.eval.summary import format_table1, summarize, write_summary

log = logging.getLogger("csot_bench.eval")


def _agent_kwargs(pairs: list[str]) -> dict:
    out = {}
    for p in pairs:
        key, sep, value = p.partition("=")
        if not sep:
            raise ValueError(f"--agent-arg takes KEY=VALUE, got {p!r}")
        out[key] = value
    return out


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="csot-eval", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--agent", help="agent name (see --list-agents)")
    p.add_argument("--checkpoint", help="the agent's weights (directory or file)")
    p.add_argument(
        "--agent-arg", action="append", default=[], metavar="KEY=VALUE", help="option of the agent's factory"
    )
    p.add_argument("--suite", default="all", choices=SUITE_CHOICES)
    p.add_argument("--split", default="all", choices=SPLIT_CHOICES)
    p.add_argument("--episodes", type=int, help="first N episodes of each list (default: all)")
    p.add_argument("--num-envs", type=int, default=1, help="parallel worker processes")
    p.add_argument("--video", action="store_true", help="MP4 rollouts of the first episodes of each list")
    p.add_argument("--video-episodes", type=int, default=2, help="videos per list with --video")
    p.add_argument("--out", help="output directory (default: eval_out/<agent>)")
    p.add_argument("--seed", type=int, default=0, help="seed of the agent (the episodes are fixed)")
    p.add_argument("--shard", default="0/1", help="i/n: play every n-th episode from i (merge with `csot-eval merge`)")
    p.add_argument("--image-size", type=int, default=128)
    p.add_argument("--cameras", nargs="+", default=["agentview", "wrist"])
    p.add_argument("--submit", metavar="FILE", help="also write a leaderboard submission to FILE")
    p.add_argument("--notes", default="", help="free text stored in the submission")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--list-agents", action="store_true", help="print the known agents and exit")
    return p


def report(summary: dict, out_dir: str, plots: bool) -> None:
    """Print the Table 1-shaped table and the per-list table; write JSON, CSV and plots."""
    paths = write_summary(summary, out_dir, plots=plots)
    group = {summary["agent"]: "privileged" if summary["privileged"] else ""}
    print(format_table1({summary["agent"]: summary["table1"]}, group))
    print()
    t = summary["by_list"]
    for r in t.itertuples():
        level = f"L{r.level}" if r.split == "test" else "  "
        print(
            f"{r.suite:9s} {r.split:5s} {level}  {r.successes:4d}/{r.episodes:<4d} {100 * r.success:5.1f}%  "
            f"[{100 * r.ci_low:5.1f}, {100 * r.ci_high:5.1f}]"
        )
    gaps = summary["gaps"]
    if not gaps.empty:
        print("\ngeneralization gap (train - test), points:")
        for r in gaps.itertuples():
            print(
                f"  {r.suite:9s} level {r.level:3s} {100 * r.train_success:5.1f} - {100 * r.test_success:5.1f} = "
                f"{100 * r.gap:+6.1f}"
            )
    print(
        f"\n{summary['episodes']} episodes, {summary['successes']} successes, {summary['errors']} agent/env errors, "
        f"{summary['physics_unstable']} physics-unstable; privileged: {str(summary['privileged']).lower()}"
    )
    if summary["first_step_successes"]:
        log.warning(
            "successes on the first step (the goal already held at reset; check the episode lists): %s",
            summary["first_step_successes"],
        )
    print(f"summary: {paths['json']} (+ CSV, table1.txt{', PNG plots' if plots else ''})")


def main_merge(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="csot-eval merge", description="Merge shard directories into one evaluation.")
    p.add_argument("dirs", nargs="+")
    p.add_argument("--out", required=True)
    p.add_argument("--submit", metavar="FILE")
    p.add_argument("--notes", default="")
    p.add_argument("--no-plots", action="store_true")
    args = p.parse_args(argv)
    try:
        cfg, records = merge_runs(args.dirs, args.out)
    except (MergeError, ValueError) as exc:
        print(f"csot-eval merge: {exc}", file=sys.stderr)
        return 2
    report(summarize(records), args.out, not args.no_plots)
    if args.submit:
        write_submission(args.submit, build_submission(cfg, records, args.notes, read_provenance(args.dirs[0])))
        print(f"submission: {args.submit}")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    os.environ.setdefault("MUJOCO_GL", "egl")
    if argv[:1] == ["merge"]:
        return main_merge(argv[1:])
    args = build_parser().parse_args(argv)
    if args.list_agents:
        for name, desc in list_agents().items():
            print(f"{name:14s} {desc}")
        return 0
    if not args.agent:
        print("csot-eval: --agent is required (see --list-agents)", file=sys.stderr)
        return 2
    try:
        cfg = EvalConfig(
            agent=args.agent,
            checkpoint=args.checkpoint,
            agent_kwargs=_agent_kwargs(args.agent_arg),
            suite=args.suite,
            split=args.split,
            episodes=args.episodes,
            seed=args.seed,
            shard=parse_shard(args.shard),
            image_size=args.image_size,
            cameras=tuple(args.cameras),
            num_envs=args.num_envs,
            video=args.video,
            video_episodes=args.video_episodes,
            out=args.out or os.path.join("eval_out", args.agent),
            progress=not args.no_progress,
        )
        records = run_eval(cfg)
    except (AgentError, ConfigMismatchError, ValueError) as exc:
        print(f"csot-eval: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"csot-eval: interrupted; finished episodes are in {cfg.out}: run the same command to resume",
            file=sys.stderr,
        )
        return 130
    except BrokenProcessPool as exc:
        print(
            f"csot-eval: a worker process died ({exc}); finished episodes are in {cfg.out}: run the same "
            f"command to resume",
            file=sys.stderr,
        )
        return 1
    report(summarize(records), cfg.out, not args.no_plots)
    if args.submit:
        try:
            write_submission(args.submit, build_submission(cfg, records, args.notes, read_provenance(cfg.out)))
        except ValueError as exc:
            print(f"csot-eval: {exc}", file=sys.stderr)
            return 2
        print(f"submission: {args.submit}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
