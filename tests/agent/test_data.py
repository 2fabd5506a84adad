"""DemoWindowDataset: windows as the policies take them; files without the needed keys are named."""

import h5py
import numpy as np
import pytest

from tests.agent.fixtures import write_demo_file
from trirelvla_agent.data import DemoWindowDataset


def test_windows_have_env_shapes_and_padded_chunks(dataset):
    assert len(dataset) == 24  # 2 demos x 12 frames
    w = dataset[11]  # last frame of demo 0: one real action, seven padded
    assert w["agentview_rgb"].shape == (128, 128, 3) and w["agentview_rgb"].dtype == np.uint8
    assert w["wrist_depth"].shape == (128, 128) and w["proprio"].shape == (15,)
    assert w["actions"].shape == (8, 7) and w["actions"].dtype == np.float32
    assert w["action_is_pad"].tolist() == [False] + [True] * 7
    assert isinstance(w["instruction"], str)


def test_missing_keys_are_named(tmp_path, make_policy):
    path = write_demo_file(str(tmp_path / "no_depth.hdf5"))
    with h5py.File(path, "a") as f:
        for demo in f["data"].values():
            del demo["obs/wrist_depth"]
    with pytest.raises(ValueError, match="wrist_depth"):
        DemoWindowDataset([path], action_horizon=8, keys=make_policy().dataset_keys)


def test_masks_are_read_only_when_present(tmp_path, make_policy):
    path = write_demo_file(str(tmp_path / "no_masks.hdf5"))
    with h5py.File(path, "a") as f:
        for demo in f["data"].values():
            del demo["obs/wrist_mask"], demo["obs/agentview_mask"]
    ds = DemoWindowDataset([path], action_horizon=8, keys=make_policy().dataset_keys)
    assert not any(k.endswith("_mask") for k in ds[0])


def test_task_balanced_sampling_gives_every_task_the_same_share(tmp_path):
    from trirelvla_agent.train.trainer import EpochSampler

    path = write_demo_file(str(tmp_path / "d.hdf5"), n_demos=3, T=10, size=16)  # place, pick, place
    ds = DemoWindowDataset([path], action_horizon=4)
    tasks = np.array([ds.reader.demos[int(d)].task for d, _ in ds.index])
    assert (tasks == "place").sum() == 2 * (tasks == "pick").sum()  # by frames, place gets two thirds
    w = ds.task_balanced_weights()
    assert np.isclose(w.sum(), 1.0) and np.isclose(w[tasks == "pick"].sum(), 0.5)
    sampler = EpochSampler(len(ds), seed=0, rank=0, world=1, per_rank_batch=4, weights=w)
    drawn = np.concatenate([list(sampler) for sampler.epoch in range(200)])
    assert abs((tasks[drawn] == "pick").mean() - 0.5) < 0.03
    assert list(EpochSampler(len(ds), 0, 0, 1, 4, w)) == list(EpochSampler(len(ds), 0, 0, 1, 4, w))  # seeded
    with pytest.raises(ValueError, match="sampling weights"):
        EpochSampler(len(ds), 0, 0, 1, 4, w[:-1])
