"""Validation of leaderboard submissions: the JSON schema, then what a schema cannot express.

Semantic checks: success equals successes / episodes; successes <= episodes; the interval contains the rate
and equals the Wilson 95% interval; the episode-list version and every checksum equal this package's lists;
every (suite, split, level) result has its list's checksum; episode counts equal the lists' lengths (or the
configured first-N); per-(suite, split) rows and the total add up from the per-level rows; the config's
`list_checksums` equal `episode_lists.checksums` and its `checkpoint_hash` the top-level one.

Provenance checks: the agent's name agrees across `agent`, `config.agent` and the run's access record
(`agent_access`, written by the harness when the run started: the observation keys it handed the agent, masks or
not, state or not); its record is self-consistent (its keys are what the harness hands an agent of that
`privileged` and `obs_mode`); `privileged` and `version` equal what the record implies; a registered agent's
declared `privileged` (a built-in's class attribute, or a plugin entry's `privileged` where it has one) equals the
record's. A learned agent's row must name its weights (`checkpoint_hash`), and weights present here (its
`config.checkpoint`, or the agent's shipped weights) must hash to it. Finally the `digest` must be the sha256 of the canonical JSON of (config, episode_lists, results,
splits, total, agent_access): a digest detects a hand edit of any of them, it does not authenticate the file;
whoever edits the numbers and recomputes the digest (the function is public) forges a consistent submission.
"""

from __future__ import annotations

import json
import os
from typing import Any

import jsonschema

from csot_bench.episodes.lists import EPISODE_LIST_VERSION, list_checksum, list_name, load_list
from csot_bench.eval.stats import wilson
from csot_bench.eval.submit import access_record, implied_privileged, submission_digest
from csot_bench.leaderboard.paths import schema_path
from csot_bench.suites import suite_names

_REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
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


def registered_privileged(name: str) -> bool | None:
    """The declared `privileged` of registered agent `name`: a built-in's (made without weights), a plugin entry's
    `privileged` attribute where it declares one; None if unregistered or not knowable without its weights."""
    from csot_bench.agents import registry

    if name in registry.BUILTINS:
        return bool(getattr(registry.make_agent(name), "privileged", False))
    try:
        agents, _ = registry._all_agents()
    except Exception:  # a broken plugin environment must not decide a submission's validity
        return None
    declared = getattr(agents.get(name), "privileged", None)
    return None if declared is None else bool(declared)


def weights_check(sub: dict[str, Any], root: str | None = None) -> None:
    """Raise SubmissionError if a learned agent's row names no weights, or names weights that are present here
    (its `config.checkpoint`, relative to the repository root, or the agent's shipped weights) but hash to
    something else. Weights that are not present are not judged: a row may come from elsewhere."""
    from csot_bench.agents import registry
    from csot_bench.eval.runner import checkpoint_hash

    try:
        agents, _ = registry._all_agents()
    except Exception:  # a broken plugin environment must not decide a submission's validity
        return
    entry = agents.get(sub["agent"])
    if entry is None or not getattr(entry, "learned", False):
        return
    if sub["checkpoint_hash"] is None:
        raise SubmissionError(f"agent {sub['agent']!r} is learned, but the row names no weights (checkpoint_hash null)")
    given = sub["config"].get("checkpoint")
    folder = os.path.join(root or _REPO_ROOT, given) if given else entry.weights
    if folder is None or not os.path.exists(folder):
        return
    actual = checkpoint_hash(folder)
    if actual != sub["checkpoint_hash"]:
        raise SubmissionError(
            f"the weights at {given or folder} hash to {actual[:12]}..., the row was measured with "
            f"{sub['checkpoint_hash'][:12]}... (re-measure the row or restore its weights)"
        )


def access_check(sub: dict[str, Any]) -> None:
    """Raise SubmissionError if the agent's name, version or `privileged` disagree with the run's access record."""
    acc = sub["agent_access"]
    names = {"agent": sub["agent"], "config.agent": sub["config"]["agent"], "agent_access.name": acc["name"]}
    if len(set(names.values())) != 1:
        raise SubmissionError(
            "agent name disagrees: " + ", ".join(f"{k} {v!r}" for k, v in names.items()) + " (renamed agent)"
        )
    expected = access_record(acc["name"], acc["version"], acc["privileged"], acc["obs_mode"], sub["config"]["cameras"])
    for key in ("obs_keys", "masks", "state", "simulator"):
        if acc[key] != expected[key]:
            raise SubmissionError(
                f"agent_access: {key} {acc[key]!r} is not what the harness hands an agent with privileged "
                f"{acc['privileged']} and obs_mode {acc['obs_mode']!r} ({expected[key]!r})"
            )
    implied = implied_privileged(acc)
    if sub["privileged"] != implied:
        raise SubmissionError(
            f"privileged is {str(sub['privileged']).lower()}, but the run's access record (privileged "
            f"{str(acc['privileged']).lower()}, masks {str(acc['masks']).lower()}, state "
            f"{str(acc['state']).lower()}) implies {str(implied).lower()}"
        )
    if sub["version"] != acc["version"]:
        raise SubmissionError(f"version {sub['version']!r} disagrees with the access record's {acc['version']!r}")
    declared = registered_privileged(sub["agent"])
    if declared is not None and declared != acc["privileged"]:
        raise SubmissionError(
            f"agent {sub['agent']!r} is registered with privileged {str(declared).lower()}, but the access record "
            f"says {str(acc['privileged']).lower()}"
        )


def digest_check(sub: dict[str, Any]) -> None:
    digest = submission_digest(sub)
    if sub["digest"] != digest:
        raise SubmissionError(
            f"digest {sub['digest'][:12]}... is not the sha256 of its config, episode_lists, results, splits, total "
            f"and agent_access ({digest[:12]}...): the file was edited after csot-eval wrote it"
        )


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
    if sub["config"].get("list_checksums") != lists["checksums"]:
        mine, theirs = sub["config"].get("list_checksums") or {}, lists["checksums"]
        differ = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
        raise SubmissionError(f"config.list_checksums disagree with episode_lists.checksums for {differ}")
    if sub["config"].get("checkpoint_hash", sub["checkpoint_hash"]) != sub["checkpoint_hash"]:
        raise SubmissionError("checkpoint_hash disagrees with config.checkpoint_hash")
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
    access_check(sub)
    weights_check(sub)
    digest_check(sub)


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
