"""`csot-eval`: score an agent on CSOT-Bench's fixed episode lists; `csot-eval merge`: join shards; `csot-eval
carry`: start a run on a new list version from one on an earlier version.

    csot-eval --agent scripted --suite all --split all --num-envs 2 --out runs/scripted
    csot-eval --agent trirelvla --checkpoint ckpt/ --suite scene --split test --episodes 20
    csot-eval --agent random --shard 0/4 --out runs/r0   # ... shards 1/4 .. 3/4 anywhere, then
    csot-eval merge runs/r0 runs/r1 runs/r2 runs/r3 --out runs/random
    csot-eval carry runs/old --out runs/new   # then the old run's command with --out runs/new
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
from csot_bench.cliargs import (
    ArgumentParser,
    UsageError,
    add_dataclass_arguments,
    dataclass_from_args,
    field_docs,
    run_command,
)
from csot_bench.eval.carry import CarryError, carry_run
from csot_bench.eval.config import HARNESS_FIELDS, EvalConfig, parse_shard
from csot_bench.eval.merge import MergeError, merge_runs
from csot_bench.eval.runner import ConfigMismatchError, run_eval
from csot_bench.eval.submit import build_submission, read_provenance, write_submission
from csot_bench.eval.summary import format_table1, summarize, write_summary

log = logging.getLogger("csot_bench.eval")


def _agent_kwargs(pairs: list[str]) -> dict:
    """`["k=v", ...]` -> `{"k": "v", ...}` (values stay text; the agent's factory converts them)."""
    out = {}
    for p in pairs:
        key, sep, value = p.partition("=")
        if not sep:
            raise UsageError(f"--agent-arg takes KEY=VALUE, got {p!r}")
        out[key] = value
    return out


USAGE = """%(prog)s --agent AGENT [OPTIONS]
       %(prog)s merge DIR [DIR ...] --out OUT [--submit FILE] [--notes NOTES] [--no-plots]
       %(prog)s carry DIR --out OUT
       %(prog)s --list-agents"""


def build_parser() -> argparse.ArgumentParser:
    """Command-line parser of `csot-eval` (EvalConfig's fields are its options) and of `csot-eval merge`."""
    p = ArgumentParser(prog="csot-eval", usage=USAGE, description=__doc__)
    docs = field_docs(EvalConfig)
    run = p.add_argument_group("evaluation (the configuration saved as OUT/config.json)")
    add_dataclass_arguments(run, EvalConfig, skip=(*HARNESS_FIELDS, "agent_kwargs", "shard", "out"))
    run.add_argument(
        "--agent-arg",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="keyword argument of the agent's factory, as text (repeat for several)",
    )
    run.add_argument(
        "--shard",
        default="0/1",
        metavar="I/N",
        help="this run plays the episodes whose position in the selection is I modulo N (0 <= I < N); join "
        "the shards' directories with `csot-eval merge`",
    )
    out = p.add_argument_group("output")
    out.add_argument("--out", default=None, help=docs["out"] + " (default: eval_out/AGENT)")
    out.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    out.add_argument("--submit", metavar="FILE", help="also write a leaderboard submission to FILE")
    out.add_argument("--notes", default="", help="free text stored in the submission")
    out.add_argument("--list-agents", action="store_true", help="print the known agents and exit")
    sub = p.add_subparsers(dest="command", title="subcommands", metavar="COMMAND", prog="csot-eval")
    m = sub.add_parser(
        "merge",
        help="join the shard directories of one evaluation (--shard I/N) into one run",
        description="Merge the shard directories of one evaluation (`csot-eval --shard I/N`, run anywhere)\n"
        "into one run: its config.json, results.jsonl and summary, as if it had run unsharded.",
    )
    m.add_argument("dirs", nargs="+", metavar="DIR", help="output directory of a shard (its --out)")
    m.add_argument("--out", required=True, help="new directory for the merged run")
    m.add_argument("--submit", metavar="FILE", help="also write a leaderboard submission to FILE")
    m.add_argument("--notes", default="", help="free text stored in the submission")
    m.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    c = sub.add_parser(
        "carry",
        help="start a run on the current episode lists from a run on an earlier version of them",
        description="Write OUT: DIR's configuration on the current episode lists and DIR's records of every\n"
        "list whose checksum did not change (the same episodes). Then run DIR's command with --out OUT: it\n"
        "plays only the lists that were redrawn. Valid only where the simulator playing the carried lists'\n"
        "episodes is unchanged since DIR ran.",
    )
    c.add_argument("dir", metavar="DIR", help="output directory of the earlier run (its --out)")
    c.add_argument("--out", required=True, help="new directory for the run on the current lists")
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


def _carry(args: argparse.Namespace) -> int:
    cfg, note = carry_run(args.dir, args.out)
    print(
        f"carried {note['carried_episodes']} episodes of {len(note['carried_lists'])} unchanged lists "
        f"({note['source_list_version']} -> {note['list_version']}) into {cfg.out}; still to play: "
        + (", ".join(note["lists_to_play"]) or "nothing")
    )
    return 0


def _merge(args: argparse.Namespace) -> int:
    _check_out_dir(args.out)
    cfg, records = merge_runs(args.dirs, args.out)
    report(summarize(records), args.out, not args.no_plots)
    if args.submit:
        write_submission(args.submit, build_submission(cfg, records, args.notes, read_provenance(args.dirs[0])))
        print(f"submission: {args.submit}")
    return 0


def main_merge(argv: list[str]) -> int:
    """`csot-eval merge ARGV`."""
    return main(["merge", *argv])


def _check_out_dir(out: str) -> None:
    if os.path.exists(out) and not os.path.isdir(out):
        raise UsageError(f"--out {out!r} is a file; it must be a directory (new, or a run to resume)")


def config_from_args(args: argparse.Namespace) -> EvalConfig:
    """The EvalConfig of parsed `csot-eval` options (`--out` defaults to eval_out/AGENT)."""
    if not args.agent:
        raise UsageError("--agent is required (see --list-agents)")
    return dataclass_from_args(
        EvalConfig,
        args,
        agent_kwargs=_agent_kwargs(args.agent_arg),
        shard=parse_shard(args.shard),
        out=args.out or os.path.join("eval_out", args.agent),
    )


def _evaluate(args: argparse.Namespace) -> int:
    if args.list_agents:
        for name, desc in list_agents().items():
            print(f"{name:14s} {desc}")
        return 0
    cfg = config_from_args(args)
    _check_out_dir(cfg.out)
    try:
        records = run_eval(cfg)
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
        write_submission(args.submit, build_submission(cfg, records, args.notes, read_provenance(cfg.out)))
        print(f"submission: {args.submit}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of `csot-eval`; returns the exit status (2: a user error, printed as one line)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    os.environ.setdefault("MUJOCO_GL", "egl")
    parser = build_parser()

    def dispatch() -> int:
        args = parser.parse_args(argv)
        if args.command == "merge":
            return run_command("csot-eval merge", lambda: _merge(args), errors=(MergeError, OSError))
        if args.command == "carry":
            return run_command("csot-eval carry", lambda: _carry(args), errors=(CarryError, OSError, ValueError))
        return _evaluate(args)

    return run_command("csot-eval", dispatch, errors=(AgentError, ConfigMismatchError, OSError))


if __name__ == "__main__":
    sys.exit(main())
