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


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="csot-leaderboard", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="cmd", required=True)
    v = sub.add_parser("validate", help="check submission files")
    v.add_argument("files", nargs="*", help="files or directories (default: every JSON file in leaderboards/)")
    r = sub.add_parser("render", help="write leaderboards/README.md")
    r.add_argument("--dir", default=None, help="leaderboard directory (default: the repository's leaderboards/)")
    args = p.parse_args(argv)
    if args.cmd == "render":
        try:
            path = write_readme(args.dir)
        except SubmissionError as exc:
            print(f"rejected: {exc}", file=sys.stderr)
            return 1
        print(f"wrote {path}")
        return 0
    files = []
    for f in args.files or [leaderboard_dir()]:
        files += sorted(glob.glob(os.path.join(f, "**", "*.json"), recursive=True)) if os.path.isdir(f) else [f]
    bad = 0
    for f in files:
        try:
            what = check_any(f)
            print(f"ok: {f}: {what}")
        except (SubmissionError, ValueError, KeyError, OSError, jsonschema.SchemaError) as exc:
            bad += 1
            print(f"rejected: {exc if str(f) in str(exc) else f'{f}: {exc}'}", file=sys.stderr)
    return 1 if bad or not files else 0


if __name__ == "__main__":
    sys.exit(main())
