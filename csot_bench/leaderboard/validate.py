"""Validation of leaderboard submissions: the JSON schema, then what a schema cannot express.

Semantic checks: success equals successes / episodes; successes <= episodes; the interval contains the rate
and equals the Wilson 95% interval; the episode-list version and every checksum equal this package's lists;
every (suite, split, level) result has its list's checksum; episode counts equal the lists' lengths (or the
configured first-N); per-(suite, split) rows and the total add up from the per-level rows.
"""

from __future__ import annotations

import json
from typing import Any

import jsonschema

from csot_bench.episodes.lists import EPISODE_LIST_VERSION, list_checksum, list_name, load_list
from csot_bench.eval.stats import wilson
from csot_bench.leaderboard.paths import schema_path
from csot_bench.suites import suite_names

RATE_TOL = 5e-4
"""Rates and interval ends may be rounded to 3 decimals."""


class SubmissionError(ValueError):
    """A submission is malformed; the message says why."""


def load_schema() -> dict[str, Any]:
    with open(schema_path()) as f:
        return json.load(f)


def _check_cell(where: str, c: dict[str, Any]) -> None:
    n, k, p, lo, hi = c["episodes"], c["successes"], c["success"], c["ci_low"], c["ci_high"]
    if not 0 <= p <= 1:
        raise SubmissionError(f"{where}: success {p} is outside [0, 1]")
    if k > n:
        raise SubmissionError(f"{where}: {k} successes out of {n} episodes")
    if abs(p - k / n) > RATE_TOL:
        raise SubmissionError(f"{where}: success {p} disagrees with {k} successes / {n} episodes = {k / n:.4f}")
    if not lo - RATE_TOL <= p <= hi + RATE_TOL:
        raise SubmissionError(f"{where}: interval [{lo}, {hi}] does not contain the success rate {p}")
    wlo, whi = wilson(k, n)
    if abs(lo - wlo) > RATE_TOL or abs(hi - whi) > RATE_TOL:
        raise SubmissionError(f"{where}: interval [{lo}, {hi}] is not the Wilson 95% interval [{wlo:.4f}, {whi:.4f}]")


def _sum(cells: list[dict[str, Any]]) -> tuple[int, int]:
    return sum(c["successes"] for c in cells), sum(c["episodes"] for c in cells)


def semantic_check(sub: dict[str, Any]) -> None:
    """Raise SubmissionError naming the first problem of a schema-valid submission."""
    lists = sub["episode_lists"]
    if lists["version"] != EPISODE_LIST_VERSION:
        raise SubmissionError(f"episode lists {lists['version']!r} are not this benchmark's {EPISODE_LIST_VERSION!r}")
    for name, digest in lists["checksums"].items():
        suite, _, rest = name.partition("_")
        split = "train" if rest == "train" else "test"
        level = 0 if split == "train" else int(rest.rpartition("L")[2]) if rest.startswith("test_L") else -1
        if level < 0 or suite not in suite_names(external=False) or list_name(suite, split, level) != name:
            raise SubmissionError(f"episode_lists: unknown list {name!r}")
        try:
            expected = list_checksum(suite, split, level)
        except KeyError as exc:
            raise SubmissionError(f"episode_lists: unknown list {name!r}") from exc
        if digest != expected:
            raise SubmissionError(
                f"episode_lists: checksum of {name} is {digest[:12]}..., the benchmark's is "
                f"{expected[:12]}... (scored on other episodes)"
            )
    per_split: dict[tuple[str, str], list] = {}
    first_n = sub["config"].get("episodes")
    seen = set()
    for r in sub["results"]:
        key = (r["suite"], r["split"], r["level"])
        where = f"results[{r['suite']}/{r['split']}/L{r['level']}]"
        if key in seen:
            raise SubmissionError(f"{where}: appears twice")
        seen.add(key)
        if (r["split"] == "train") != (r["level"] == 0):
            raise SubmissionError(f"{where}: train results have level 0 and test results levels 1-3")
        name = list_name(*key)
        if name not in lists["checksums"]:
            raise SubmissionError(f"{where}: no checksum for its episode list {name!r}")
        _check_cell(where, r)
        length = len(load_list(*key))
        expected_n = min(length, first_n) if first_n else length
        if r["episodes"] != expected_n:
            raise SubmissionError(
                f"{where}: {r['episodes']} episodes, but the list {name} gives {expected_n} "
                f"(length {length}, config episodes {first_n})"
            )
        per_split.setdefault((r["suite"], r["split"]), []).append(r)
    split_keys = set()
    for s in sub["splits"]:
        key = (s["suite"], s["split"])
        where = f"splits[{s['suite']}/{s['split']}]"
        _check_cell(where, s)
        if key not in per_split:
            raise SubmissionError(f"{where}: no per-level results for it")
        k, n = _sum(per_split[key])
        if (s["successes"], s["episodes"]) != (k, n):
            raise SubmissionError(
                f"{where}: {s['successes']}/{s['episodes']} episodes, but its levels add up to {k}/{n}"
            )
        split_keys.add(key)
    if split_keys != set(per_split):
        raise SubmissionError(f"splits: missing rows for {sorted(set(per_split) - split_keys)}")
    _check_cell("total", sub["total"])
    k, n = _sum(sub["results"])
    if (sub["total"]["successes"], sub["total"]["episodes"]) != (k, n):
        raise SubmissionError(
            f"total: {sub['total']['successes']}/{sub['total']['episodes']} episodes, but the results add up to {k}/{n}"
        )


def validate_submission(sub: Any) -> None:
    """Raise SubmissionError with the reason if `sub` (a parsed submission) is not valid."""
    validator = jsonschema.Draft202012Validator(load_schema())
    errors = sorted(validator.iter_errors(sub), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        path = "/".join(str(p) for p in e.absolute_path) or "(top level)"
        raise SubmissionError(f"schema: at {path}: {e.message}")
    semantic_check(sub)


def validate_file(path: str) -> dict[str, Any]:
    """Parse and validate a submission file; returns it, or raises SubmissionError naming the file."""
    try:
        with open(path) as f:
            sub = json.load(f)
    except (OSError, json.JSONDecodeError) as exc:
        raise SubmissionError(f"{path}: cannot read JSON: {exc}") from exc
    try:
        validate_submission(sub)
    except SubmissionError as exc:
        raise SubmissionError(f"{path}: {exc}") from exc
    return sub
