"""csot-replay's comparison logic (on the fake simulator) and the csot-data info / show commands."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
from PIL import Image

from csot_bench.data import viz
from csot_bench.data.cli import main as data_main
from csot_bench.data.cli import spec_factors
from csot_bench.data.replay import compare_states, replay_file
from csot_bench.labels import MASK_LABELS
from tests.data.fakes import FakeEnv


def test_compare_states():
    rec = np.arange(12.0).reshape(4, 3)
    assert compare_states(rec, rec.copy(), 1e-9).ok
    off = rec.copy()
    off[2, 1] += 1e-6
    div = compare_states(rec, off, 1e-9)
    assert (div.first_step, div.steps) == (2, 4) and np.isclose(div.max_abs, 1e-6)
    assert compare_states(rec, off, 1e-5).ok
    assert compare_states(rec, rec[:3], 1e-9).first_step == 3  # replay ended early
    assert compare_states(rec, np.zeros((4, 5)), 1e-9).first_step == 0  # the state layout changed
    nan = rec.copy()
    nan[1, 0] = np.nan
    assert compare_states(rec, nan, 1e-9).first_step == 1


def test_replay_reproduces_recorded_states_and_finds_tampering(small_dataset, tmp_path):
    path, _ = small_dataset
    results = replay_file(path, make_env=lambda _p: FakeEnv())
    assert len(results) == 9 and all(d.ok and d.max_abs == 0.0 for d in results.values())
    bad = str(tmp_path / "tampered.hdf5")
    shutil.copyfile(path, bad)
    with h5py.File(bad, "a") as f:
        f["data/demo_4/states"][3, 0] += 1e-3
    results = replay_file(bad, demos=[3, 4], make_env=lambda _p: FakeEnv())
    assert results["demo_3"].ok
    assert results["demo_4"].first_step == 3 and np.isclose(results["demo_4"].max_abs, 1e-3)


def test_info_counts_tasks_splits_and_factors(small_dataset, capsys):
    path, _ = small_dataset
    assert data_main(["info", path]) == 0
    out = capsys.readouterr().out
    assert "demos 9," in out and "per split: train 9" in out
    for task in ("pick_cube", "push_mug", "stack_block"):
        assert any(line.split()[:2] == [task, "3"] for line in out.splitlines())
    assert "scene.table:" in out and "objects[].category:" in out and "scene.light: " in out
    assert "seed" not in [line.split(":")[0].strip() for line in out.splitlines()]


def test_spec_factors_are_generic():
    spec = {
        "task": "pick",
        "seed": 3,
        "level": 2,
        "scene": {"table": "oak", "light": {"hue": 0.1}},
        "objects": [{"category": "mug", "pos": [0.1, 0.2]}, {"category": "cube"}],
        "tags": ["a", "b"],
    }
    got = sorted(spec_factors(spec))
    assert got == sorted(
        [
            ("task", "pick"),
            ("level", 2),
            ("scene.table", "oak"),
            ("scene.light.hue", 0.1),
            ("objects[].category", "mug"),
            ("objects[].pos[]", 0.1),
            ("objects[].pos[]", 0.2),
            ("objects[].category", "cube"),
            ("tags[]", "a"),
            ("tags[]", "b"),
        ]
    )


def test_show_png_and_mp4(small_dataset, tmp_path, capsys):
    path, _ = small_dataset
    png = str(tmp_path / "strip.png")
    assert data_main(["show", path, "--demo", "2", "--out", png, "--frames", "4"]) == 0
    img = Image.open(png)
    assert img.width >= 4 * 128 and img.height > 4 * 128  # 2 cameras x (RGB row + mask row), upscaled
    mp4 = str(tmp_path / "demo.mp4")
    assert data_main(["show", path, "--demo", "2", "--out", mp4]) == 0
    assert (tmp_path / "demo.mp4").stat().st_size > 1000
    assert data_main(["show", path, "--demo", "99"]) == 2
    assert "out of range" in capsys.readouterr().err


def test_overlay_uses_fixed_label_colours():
    rgb = np.full((2, len(MASK_LABELS), 3), 100, np.uint8)
    mask = np.tile(np.arange(len(MASK_LABELS), dtype=np.uint8), (2, 1))
    out = viz.overlay(rgb, mask, alpha=1.0)
    np.testing.assert_array_equal(out[0, 0], [100, 100, 100])  # background untouched
    for label in range(1, len(MASK_LABELS)):
        np.testing.assert_array_equal(out[1, label], viz.LABEL_COLOURS[label])
    assert set(viz.LABEL_COLOURS) == set(MASK_LABELS)
