"""Write-read round trip: what the collector produced is what the reader returns, in a deterministic order."""

from __future__ import annotations

import json
import multiprocessing
import os
import pickle

import h5py
import numpy as np
from datagen_helpers import TASKS, expected_demos, make_config

from csot_bench.data import DemoReader, schema
from csot_bench.data.generate import generate
from csot_bench.data.staging import episode_seed
from csot_bench.labels import MASK_LABELS


def test_round_trip_arrays_attrs_and_order(small_dataset):
    path, cfg = small_dataset
    expected = expected_demos(cfg)
    with DemoReader([path]) as reader, h5py.File(path, "r") as f:
        assert len(reader.demos) == len(TASKS) * cfg.episodes_per_task == len(expected)
        assert [d.key for d in reader.demos] == [f"demo_{i}" for i in range(len(expected))]
        for i, (task, attempt, demo) in enumerate(expected):
            ref = reader.demos[i]
            assert (ref.task, ref.instruction, ref.num_samples) == (task, demo.attrs["instruction"], len(demo.actions))
            assert ref.spec == json.loads(demo.attrs["episode_spec"])
            group = f[f"data/demo_{i}"]
            assert group.attrs["attempt"] == attempt
            assert group.attrs["seed"] == episode_seed(cfg.seed, task, attempt)
            data = reader.read_demo(i)
            for key, value in demo.obs.items():
                np.testing.assert_array_equal(data[key], value)
                assert data[key].dtype == value.dtype
            np.testing.assert_array_equal(data["actions"], demo.actions)
            np.testing.assert_array_equal(data["states"], demo.states)
            np.testing.assert_array_equal(data["rewards"], demo.rewards)
            np.testing.assert_array_equal(data["dones"], demo.dones)
        attrs = f.attrs
        assert attrs[schema.ATTR_ENV_ID] == "CSOT/Scene-v0"
        assert json.loads(attrs[schema.ATTR_ENV_KWARGS]) == cfg.env_kwargs
        assert json.loads(attrs[schema.ATTR_GENERATION_ARGS])["tasks"] == list(TASKS)
        assert json.loads(attrs[schema.ATTR_MASK_LABELS]) == {str(k): v for k, v in MASK_LABELS.items()}
        assert f["data"].attrs["total"] == sum(d.num_samples for d in reader.demos)
        rgb = f["data/demo_0/obs/agentview_rgb"]
        assert rgb.chunks == (1, 16, 16, 3) and rgb.compression == "gzip" and rgb.fletcher32


def test_staging_folder_removed_and_rerun_is_a_no_op(small_dataset):
    path, cfg = small_dataset
    assert not os.path.exists(path + ".parts")
    before = os.stat(path).st_mtime_ns
    assert generate(cfg, progress=False) == {}
    assert os.stat(path).st_mtime_ns == before


def test_every_mask_label_is_documented(small_dataset):
    path, _ = small_dataset
    with DemoReader([path]) as reader:
        mask_keys = [k for k in reader.obs_keys if k.endswith("_mask")]
        assert mask_keys == ["agentview_mask", "wrist_mask"]
        seen = set()
        for _, data in reader.iter_demos(mask_keys):
            for key in mask_keys:
                assert data[key].dtype == np.uint8
                seen |= set(np.unique(data[key]).tolist())
    assert seen <= set(MASK_LABELS)
    assert seen == set(MASK_LABELS)  # the fake frames use every label, so all are exercised


def test_windows_pad_at_both_ends(small_dataset):
    path, _ = small_dataset
    with DemoReader([path]) as reader:
        idx = reader.window_index(obs_horizon=3, action_horizon=4)
        assert idx.shape == (sum(d.num_samples for d in reader.demos), 2)
        demo_idx = 1
        data = reader.read_demo(demo_idx)
        length = reader.demos[demo_idx].num_samples
        np.testing.assert_array_equal(idx[idx[:, 0] == demo_idx][:, 1], np.arange(length))
        start = reader.get_window(demo_idx, 0, obs_horizon=3, action_horizon=4)
        for key in reader.obs_keys:
            assert start[key].shape == (3, *data[key].shape[1:])
            np.testing.assert_array_equal(start[key], data[key][[0, 0, 0]])
        np.testing.assert_array_equal(start["actions"], data["actions"][:4])
        assert not start["action_is_pad"].any()
        mid = reader.get_window(demo_idx, 2, obs_horizon=3, action_horizon=4, keys=["wrist_rgb", "proprio"])
        assert set(mid) == {"wrist_rgb", "proprio", "actions", "action_is_pad", "instruction", "task"}
        np.testing.assert_array_equal(mid["wrist_rgb"], data["wrist_rgb"][0:3])
        np.testing.assert_array_equal(mid["proprio"], data["proprio"][0:3])
        end = reader.get_window(demo_idx, length - 2, obs_horizon=3, action_horizon=4)
        np.testing.assert_array_equal(end["agentview_rgb"], data["agentview_rgb"][length - 4 : length - 1])
        rows = [length - 2, length - 1, length - 1, length - 1]
        np.testing.assert_array_equal(end["actions"], data["actions"][rows])
        assert end["actions"].dtype == np.float32
        np.testing.assert_array_equal(end["action_is_pad"], [False, False, True, True])
        assert end["task"] == reader.demos[demo_idx].task


def test_iter_frames_covers_every_frame(small_dataset):
    path, _ = small_dataset
    with DemoReader([path]) as reader:
        frames = list(reader.iter_frames(keys=["proprio"]))
        assert len(frames) == len(reader.window_index())
        assert [(f["demo_idx"], f["t"]) for f in frames] == [tuple(r) for r in reader.window_index()]
        np.testing.assert_array_equal(
            frames[5]["actions"], reader.read_demo(frames[5]["demo_idx"])["actions"][frames[5]["t"]]
        )


def _window_in_child(reader, queue):
    queue.put(reader.get_window(2, 1, 2, 2)["agentview_rgb"])


def test_reader_pickles_and_reopens_after_fork(small_dataset):
    path, _ = small_dataset
    reader = DemoReader([path])
    expected = reader.get_window(2, 1, 2, 2)["agentview_rgb"]  # opens a handle in the parent
    clone = pickle.loads(pickle.dumps(reader))
    np.testing.assert_array_equal(clone.get_window(2, 1, 2, 2)["agentview_rgb"], expected)
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_window_in_child, args=(reader, queue))
    proc.start()
    got = queue.get(timeout=30)
    proc.join(30)
    assert proc.exitcode == 0
    np.testing.assert_array_equal(got, expected)
    reader.close()


def test_depth_option_stores_depth_and_camera_parameters(tmp_path):
    cfg = make_config(
        str(tmp_path / "d.hdf5"), depth=True, episodes_per_task=1, tasks=("pick_cube",), cameras=("agentview",)
    )
    generate(cfg, progress=False)
    with DemoReader([cfg.out]) as reader:
        assert reader.obs_keys == (
            "agentview_depth",
            "agentview_extrinsics",
            "agentview_intrinsics",
            "agentview_mask",
            "agentview_rgb",
            "proprio",
        )
        w = reader.get_window(0, 0, 2, 1)
        assert w["agentview_depth"].dtype == np.float32 and w["agentview_intrinsics"].shape == (2, 3, 3)
        assert w["agentview_extrinsics"].shape == (2, 4, 4)


def test_cli_shows_progress_and_a_summary(tmp_path, capsys):
    from datagen_helpers import FAKE

    from csot_bench.data.generate import main as generate_main

    out = str(tmp_path / "p.hdf5")
    args = [
        "--suite",
        "scene",
        "--split",
        "train",
        "--episodes-per-task",
        "2",
        "--out",
        out,
        "--workers",
        "0",
        "--tasks",
        "pick_cube",
        "push_mug",
        "--image-size",
        "16",
        "--seed",
        "7",
        "--collector",
        FAKE,
    ]
    assert generate_main(args) == 0
    captured = capsys.readouterr()
    assert "4/4" in captured.err and "failed=" in captured.err  # the tqdm bar (ETA in its [elapsed<left])
    lines = captured.out.splitlines()
    assert lines[0].split() == ["task", "kept", "attempts", "failed", "failure", "reasons"]
    assert lines[1].split()[:2] == ["pick_cube", "2"] and lines[2].split()[:2] == ["push_mug", "2"]
    assert lines[-1].startswith(f"wrote {out}: 4 demos;")
    assert generate_main(args) == 0
    assert "already complete" in capsys.readouterr().out
