"""Bad input: truncated and corrupt files give an error naming the file and the demo; stats are right."""

from __future__ import annotations

import os
import shutil

import h5py
import numpy as np
import pytest

from csot_bench.data import DemoFileError, DemoReader
from csot_bench.data.cli import main as data_main


def _copy(src: str, tmp_path, name: str = "copy.hdf5") -> str:
    dst = str(tmp_path / name)
    shutil.copyfile(src, dst)
    return dst


def _chunk_offset(path: str, dataset: str, chunk: int = 0) -> int:
    with h5py.File(path, "r") as f:
        ds = f[dataset]
        return ds.id.get_chunk_info(chunk).byte_offset  # from the file start (user block included)


def _flip_bytes(path: str, offset: int, count: int = 16) -> None:
    with open(path, "r+b") as fh:
        fh.seek(offset)
        data = bytearray(fh.read(count))
        fh.seek(offset)
        fh.write(bytes(b ^ 0xFF for b in data))


@pytest.mark.parametrize("demo", [0, 4, 8])
def test_truncated_file_names_file_and_first_lost_demo(small_dataset, tmp_path, demo):
    path, _ = small_dataset
    bad = _copy(path, tmp_path)
    cut = _chunk_offset(bad, f"data/demo_{demo}/obs/agentview_rgb") + 10  # inside that demo's first frame
    with open(bad, "r+b") as fh:
        fh.truncate(cut)
    with pytest.raises(DemoFileError) as info:
        DemoReader([bad])
    assert info.value.path == bad and info.value.demo == f"demo_{demo}"
    assert f"{bad}, demo demo_{demo}: truncated" in str(info.value)


def test_file_that_is_not_hdf5(tmp_path):
    bad = tmp_path / "junk.hdf5"
    bad.write_bytes(b"not an hdf5 file" * 100)
    with pytest.raises(DemoFileError, match=f"{bad}: cannot be opened as HDF5"):
        DemoReader([str(bad)])


def test_corrupt_actions_are_caught_when_opening(small_dataset, tmp_path):
    path, _ = small_dataset
    bad = _copy(path, tmp_path)
    _flip_bytes(bad, _chunk_offset(bad, "data/demo_5/actions") + 8)
    with pytest.raises(DemoFileError, match=r"copy.hdf5, demo demo_5: truncated, corrupt or malformed") as info:
        DemoReader([bad])
    assert info.value.demo == "demo_5"


def test_corrupt_frame_is_caught_when_read(small_dataset, tmp_path, capsys):
    path, _ = small_dataset
    bad = _copy(path, tmp_path)
    _flip_bytes(bad, _chunk_offset(bad, "data/demo_2/obs/wrist_rgb", chunk=0) + 4)
    with DemoReader([bad]) as reader:  # only the last frame of each image stream is checked on opening
        reader.get_window(2, reader.demos[2].num_samples - 1, 1, 1)
        with pytest.raises(DemoFileError, match=r"copy.hdf5, demo demo_2: cannot read observations"):
            reader.get_window(2, 0, 1, 1)
        with pytest.raises(DemoFileError, match="demo demo_2"):
            reader.verify()
    assert data_main(["info", bad, "--verify"]) == 1
    assert "demo_2, obs/wrist_rgb: checksum mismatch" in capsys.readouterr().out


def test_missing_dataset_is_malformed(small_dataset, tmp_path):
    path, _ = small_dataset
    bad = _copy(path, tmp_path)
    with h5py.File(bad, "a") as f:
        del f["data/demo_3/states"]
    with pytest.raises(DemoFileError, match="demo demo_3: .*states"):
        DemoReader([bad])


def test_stored_stats_match_a_direct_computation(small_dataset):
    path, _ = small_dataset
    with h5py.File(path, "r") as f:
        keys = sorted(f["data"], key=lambda k: int(k.split("_")[1]))
        actions = np.concatenate([f[f"data/{k}/actions"][()] for k in keys]).astype(np.float64)
        proprio = np.concatenate([f[f"data/{k}/obs/proprio"][()] for k in keys]).astype(np.float64)
        stored = {key: {name: f[f"stats/{key}/{name}"][()] for name in f[f"stats/{key}"]} for key in f["stats"]}
    for key, x in (("actions", actions), ("proprio", proprio)):
        direct = {
            "mean": x.mean(0),
            "std": x.std(0),
            "min": x.min(0),
            "max": x.max(0),
            "q01": np.percentile(x, 1, axis=0),
            "q99": np.percentile(x, 99, axis=0),
        }
        assert set(stored[key]) == set(direct)
        for name, value in direct.items():
            assert stored[key][name].dtype == np.float32 and stored[key][name].shape == value.shape
            np.testing.assert_allclose(stored[key][name], value, rtol=1e-6, atol=1e-6, err_msg=f"{key}/{name}")
    with DemoReader([path]) as reader:
        for key in ("actions", "proprio"):
            for name in stored[key]:
                np.testing.assert_array_equal(reader.stats[key][name], stored[key][name])


def test_stats_of_several_files_are_those_of_their_union(small_dataset, tmp_path):
    path, _ = small_dataset
    other = _copy(path, tmp_path)
    with h5py.File(other, "a") as f:  # make the second file differ
        f["data/demo_0/actions"][...] = f["data/demo_0/actions"][()] * 0.5
    with DemoReader([path, other]) as reader:
        assert len(reader.demos) == 2 * 9 and {d.path for d in reader.demos} == {path, other}
        x = np.concatenate([reader.read_demo(i, keys=())["actions"] for i in range(len(reader.demos))])
        np.testing.assert_allclose(
            reader.stats["actions"]["q99"], np.percentile(x.astype(np.float64), 99, 0), rtol=1e-6
        )
        np.testing.assert_allclose(reader.stats["actions"]["mean"], x.astype(np.float64).mean(0), rtol=1e-5, atol=1e-7)


def test_random_corruption_is_always_a_named_error_or_harmless(small_dataset, tmp_path):
    path, _ = small_dataset
    size = os.path.getsize(path)
    rng = np.random.default_rng(1234)
    outcomes = {"ok": 0, "file": 0, "demo": 0}
    for i in range(30):
        bad = _copy(path, tmp_path, f"fuzz{i}.hdf5")
        _flip_bytes(bad, int(rng.integers(0, size - 32)), count=32)
        try:
            with DemoReader([bad]) as reader:
                reader.verify()
            outcomes["ok"] += 1  # the flip hit padding or free space
        except DemoFileError as exc:
            assert exc.path == bad and str(exc).startswith(bad)
            outcomes["demo" if exc.demo else "file"] += 1
    assert outcomes["demo"] >= 20  # almost every byte of the file belongs to a demo
