"""`csot-leaderboard validate FILE...` and `csot-leaderboard render`.

validate: every file must pass the JSON schema (leaderboards/schema.json) and the semantic checks; each
rejection prints the file and the reason, and the exit status is 1. Directories are searched for *.json;
`paper_reported.json` is checked as the paper's numbers, `schema.json` as a JSON Schema.
render: validates every submission, then writes the sorted table into leaderboards/README.md.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys

import jsonschema

from csot_bench.cliargs import ArgumentParser, UsageError, run_command
from csot_bench.leaderboard.paper import check_paper_file
from csot_bench.leaderboard.paths import leaderboard_dir
from csot_bench.leaderboard.render import write_readme
from csot_bench.leaderboard.validate import SubmissionError, validate_file


def check_any(path: str) -> str:
    """Validate one file of leaderboards/ by its kind; returns what it was; raises ValueError on rejection."""
    name = os.path.basename(path)
    if name == "schema.json":
        with open(path) as f:
            jsonschema.Draft202012Validator.check_schema(json.load(f))
        return "schema"
    if name == "paper_reported.json":
        with open(path) as f:
            check_paper_file(json.load(f))
        return "paper numbers (reported, not comparable)"
    sub = validate_file(path)
    return f"submission {sub['agent']} ({sub['total']['episodes']} episodes)"


def build_parser() -> argparse.ArgumentParser:
    """Command-line parser of `csot-leaderboard` and its subcommands."""
    p = ArgumentParser(prog="csot-leaderboard", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True, title="subcommands", metavar="COMMAND")
    v = sub.add_parser(
        "validate",
        help="check submission files",
        description="Check leaderboard files: the JSON schema and the semantic checks (exit status 1 if any is "
        "rejected).",
    )
    v.add_argument(
        "files",
        nargs="*",
        metavar="FILE",
        help="files or directories, searched for *.json (default: every JSON file in leaderboards/)",
    )
    r = sub.add_parser(
        "render",
        help="write leaderboards/README.md",
        description="Validate every submission, then write the sorted table into the leaderboard's README.md.",
    )
    r.add_argument("--dir", default=None, help="leaderboard directory (default: the repository's leaderboards/)")
    return p


def _render(directory: str | None) -> int:
    if directory is not None and not os.path.isdir(directory):
        raise UsageError(f"--dir {directory!r} is not a directory")
    try:
        path = write_readme(directory)
    except SubmissionError as exc:
        print(f"rejected: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {path}")
    return 0


def _validate(paths: list[str]) -> int:
    missing = [f for f in paths if not os.path.exists(f)]
    if missing:
        raise UsageError(f"no such file or directory: {', '.join(missing)}")
    files = []
    for f in paths or [leaderboard_dir()]:
        files += sorted(glob.glob(os.path.join(f, "**", "*.json"), recursive=True)) if os.path.isdir(f) else [f]
    if not files:
        raise UsageError(f"no *.json file in {', '.join(paths or [leaderboard_dir()])}")
    bad = 0
    for f in files:
        try:
            what = check_any(f)
            print(f"ok: {f}: {what}")
        except (SubmissionError, ValueError, KeyError, OSError, jsonschema.SchemaError) as exc:
            bad += 1
            print(f"rejected: {exc if str(f) in str(exc) else f'{f}: {exc}'}", file=sys.stderr)
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of `csot-leaderboard`; exit status 1 if a file is rejected, 2 on a user error."""
    parser = build_parser()

    def run() -> int:
        args = parser.parse_args(argv)
        if args.cmd == "render":
            return run_command("csot-leaderboard render", lambda: _render(args.dir), errors=(OSError,))
        return run_command("csot-leaderboard validate", lambda: _validate(args.files))

    return run_command("csot-leaderboard", run)


if __name__ == "__main__":
    sys.exit(main())
