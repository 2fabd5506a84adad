"""Helpers of the evaluation-harness tests: small in-process runs and the csot-eval subprocess."""

from __future__ import annotations

import os
import subprocess
import sys

from csot_bench.eval.config import EvalConfig
from csot_bench.eval.results import comparable

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def small_config(out: str, **kw) -> EvalConfig:
    """random agent, task suite, train + test, first 3 episodes of each list: 12 episodes, a few seconds."""
    args = dict(agent="random", suite="task", split="all", episodes=3, seed=3, out=out, progress=False)
    args.update(kw)
    return EvalConfig(**args)


def by_id(records) -> dict:
    return {r["id"]: comparable(r) for r in records}


def csot_eval(args: list[str], mark: str = "", **popen) -> subprocess.Popen:
    """Start `csot-eval ARGS` (as `python -m csot_bench.eval.cli`) in the repository root; `mark` goes into the
    environment as CSOT_TEST_MARK so that its processes can be found (`marked_pids`)."""
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONUNBUFFERED="1", CSOT_TEST_MARK=mark)
    return subprocess.Popen(
        [sys.executable, "-m", "csot_bench.eval.cli", *args],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        **popen,
    )


def marked_pids(mark: str) -> list[int]:
    """Live processes whose environment holds CSOT_TEST_MARK=mark (zombies excluded)."""
    needle = f"CSOT_TEST_MARK={mark}".encode()
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as f:
                if needle not in f.read().split(b"\0"):
                    continue
            with open(f"/proc/{entry}/stat") as f:
                if f.read().rsplit(")", 1)[1].split()[0] == "Z":
                    continue
        except OSError:
            continue
        pids.append(int(entry))
    return pids
