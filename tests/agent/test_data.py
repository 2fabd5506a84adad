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
