"""Fixtures of the evaluation-harness tests."""

from __future__ import annotations

import pytest
from eval_helpers import small_config

from csot_bench.eval.runner import run_eval


@pytest.fixture(scope="session")
def whole_run(tmp_path_factory):
    """An uninterrupted, unsharded small run (the reference of the resume and merge tests)."""
    cfg = small_config(str(tmp_path_factory.mktemp("whole")))
    return cfg, run_eval(cfg)
