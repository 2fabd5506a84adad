"""The memory-mapped frame cache gives the reader's windows without decompressing, and rebuilds when stale."""

import os
import pickle

import numpy as np
import pytest

from csot_bench.data.frame_cache import FrameCache
from csot_bench.data.reader import DemoReader
from tests.agent.fixtures import write_demo_file


@pytest.fixture()
def demo_path(tmp_path):
    return write_demo_file(str(tmp_path / "demos.hdf5"), n_demos=3, T=9, seed=1)


def test_cached_windows_equal_the_file_windows(demo_path, tmp_path):
    plain, cached = DemoReader([demo_path]), DemoReader([demo_path])
    cache = cached.attach_cache(tmp_path / "cache")
    assert set(cache.keys) == set(plain.obs_keys) - {"proprio"}
    assert any(k.endswith("_depth") for k in cache.keys)
    for demo_idx, t in plain.window_index(2, 4)[::3]:
        a = plain.get_window(demo_idx, t, 2, 4)
        b = cached.get_window(demo_idx, t, 2, 4)
        assert a.keys() == b.keys()
        for k, v in a.items():
            if k.endswith("_depth"):  # stored as float16, read back as float32
                assert b[k].dtype == np.float32
                np.testing.assert_allclose(b[k], v, rtol=2**-11, atol=0)
            elif isinstance(v, np.ndarray):
                assert b[k].dtype == v.dtype and np.array_equal(b[k], v), k
            else:
                assert b[k] == v
    assert np.load(tmp_path / "cache" / "agentview_depth.npy", mmap_mode="r").dtype == np.float16


def test_cache_is_reused_rebuilt_when_stale_and_pickles_small(demo_path, tmp_path):
    folder = tmp_path / "cache"
    with DemoReader([demo_path]) as r:
        r.attach_cache(folder, ["agentview_rgb"])
    stamp = os.stat(folder / "agentview_rgb.npy").st_mtime_ns
    with DemoReader([demo_path]) as r:
        r.attach_cache(folder, ["agentview_rgb"])  # reused
    assert os.stat(folder / "agentview_rgb.npy").st_mtime_ns == stamp
    with DemoReader([demo_path]) as r:
        r.attach_cache(folder, ["agentview_rgb", "wrist_rgb"])  # a new key: rebuilt with both
    assert (folder / "wrist_rgb.npy").is_file() and (folder / "agentview_rgb.npy").is_file()
    write_demo_file(demo_path, n_demos=2, T=7, seed=2)  # the source changed: rebuilt to match
    os.utime(demo_path, ns=(stamp + 10**9, stamp + 10**9))
    r2 = DemoReader([demo_path])
    cache = r2.attach_cache(folder, ["agentview_rgb"])
    assert len(cache.offsets) == 2
    with DemoReader([demo_path]) as plain:
        assert np.array_equal(r2.get_window(1, 6)["agentview_rgb"], plain.get_window(1, 6)["agentview_rgb"])
    assert len(pickle.dumps(cache)) < 10_000  # workers map the files themselves
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]


def test_unknown_cache_key_is_an_error_naming_it(demo_path, tmp_path):
    with pytest.raises(ValueError, match="no_such_rgb"):
        DemoReader([demo_path]).attach_cache(tmp_path / "c", ["no_such_rgb"])
    assert not FrameCache._read_meta(tmp_path / "c")


def test_building_keeps_no_dataset_open_per_demo(tmp_path):
    """An open HDF5 dataset keeps its chunk cache: a build that left one open per (demo, key) held 15.8 GiB
    after caching 735 demos. The build reads each demo's frames straight into the memory map instead."""
    path = write_demo_file(str(tmp_path / "many.hdf5"), n_demos=6, T=5, seed=3)
    reader = DemoReader([path])
    cache = reader.attach_cache(tmp_path / "cache")
    assert len(reader._datasets) <= len(cache.keys)  # at most the first demo's handle per key
    with DemoReader([path]) as plain:
        for demo_idx in range(6):
            window = plain.get_window(demo_idx, 4)
            assert np.array_equal(reader.get_window(demo_idx, 4)["agentview_rgb"], window["agentview_rgb"])
