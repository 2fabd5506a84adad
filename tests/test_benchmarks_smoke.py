"""Smoke check of `benchmarks/train_speed.py`: one agent, one timed step on a small generated demo file."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_train_speed_prints_and_writes_a_row(tmp_path: Path) -> None:
    out = tmp_path / "speed.json"
    cmd = [
        sys.executable, str(ROOT / "benchmarks" / "train_speed.py"), "--agents", "openvla", "--steps", "1",
        "--warmup", "0", "--batch-size", "8", "--peak-repeats", "2", "--peak-size", "256", "--json", str(out),
    ]  # fmt: skip
    env = {**os.environ, "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "samples/s" in proc.stdout and "matmul peak" in proc.stdout
    result = json.loads(out.read_text())
    (row,) = result["rows"]
    assert row["agent"] == "openvla" and row["samples_per_s"] > 0 and row["gflops_per_step"] > 0
    assert 0 <= row["loader_share"] <= 1 and result["matmul_peak_gflops_per_s"] > 0
