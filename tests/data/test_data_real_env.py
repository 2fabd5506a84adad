"""The pipeline on the real simulator: generate, replay bit for bit, mask labels; expert checks once they exist."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

from csot_bench.data import DemoReader
from csot_bench.data.generate import generate
from csot_bench.data.generate_config import GenerateConfig
from csot_bench.data.replay import replay_file
from csot_bench.labels import MASK_LABELS

RANDOM = "tests.data.fakes:RandomActionCollector"
_HAS_EXPERTS = importlib.util.find_spec("csot_bench.experts.collect") is not None


@pytest.fixture(scope="module")
def real_dataset(tmp_path_factory) -> str:
    out = str(tmp_path_factory.mktemp("real") / "scene_train.hdf5")
    cfg = GenerateConfig(
        suite="scene",
        split="train",
        episodes_per_task=1,
        out=out,
        workers=0,
        tasks=("push", "place-in"),
        image_size=32,
        collector=RANDOM,
        seed=3,
        depth=True,
    )
    generate(cfg, progress=False)
    return out


def test_replay_reproduces_recorded_states_on_the_simulator(real_dataset):
    results = replay_file(real_dataset)
    assert len(results) == 2
    for key, div in results.items():
        assert div.ok and div.max_abs == 0.0 and div.steps > 1, key


def test_real_masks_use_documented_labels_and_specs_rebuild(real_dataset):
    with DemoReader([real_dataset]) as reader:
        assert [d.task for d in reader.demos] == ["push", "place-in"]
        for ref, data in reader.iter_demos():
            assert ref.spec["task"] == ref.task and ref.instruction
            for cam in ("agentview", "wrist"):
                labels = set(np.unique(data[f"{cam}_mask"]).tolist())
                assert labels <= set(MASK_LABELS) and {1, 2} & labels  # the robot is in view
                assert data[f"{cam}_depth"].dtype == np.float32 and np.isfinite(data[f"{cam}_depth"]).all()
            assert data["states"].dtype == np.float64 and data["actions"].shape[1] == 7
            json.dumps(ref.spec)


@pytest.mark.slow
@pytest.mark.skipif(not _HAS_EXPERTS, reason="csot_bench.experts.collect is not written yet")
def test_expert_demos_generate_and_replay(tmp_path):
    out = str(tmp_path / "expert.hdf5")
    cfg = GenerateConfig(suite="scene", split="train", episodes_per_task=2, out=out, workers=2, image_size=64)
    summary = generate(cfg, progress=False)
    assert all(s["successes"] == 2 for s in summary.values())
    assert all(d.ok for d in replay_file(out).values())


def test_replay_cli_reports_each_demo(real_dataset, capsys):
    from csot_bench.data.replay import main as replay_main

    assert replay_main([real_dataset, "--demos", "1"]) == 0
    out = capsys.readouterr().out
    assert "demo_1" in out and "1/1 demos reproduced within atol=1e-09" in out
