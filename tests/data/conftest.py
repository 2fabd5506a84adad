"""Shared fixtures of the dataset tests."""

from __future__ import annotations

import os

import pytest
from datagen_helpers import make_config

from csot_bench.data.generate import generate
from csot_bench.data.generate_config import GenerateConfig

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# The fake collectors are loaded as `tests.data.fakes:...` by `csot-generate` subprocesses and worker processes.
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p)


@pytest.fixture(scope="session")
def small_dataset(tmp_path_factory) -> tuple[str, GenerateConfig]:
    """One generated dataset shared by the read-only tests."""
    out = os.path.join(tmp_path_factory.mktemp("ds"), "scene_train.hdf5")
    cfg = make_config(out)
    generate(cfg, progress=False)
    return out, cfg
