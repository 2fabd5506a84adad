"""Observations are what the contract says: upright images, correct masks, consistent camera parameters."""

import gymnasium as gym
import numpy as np
import pytest

import csot_bench  # noqa: F401
from csot_bench import labels


@pytest.fixture(scope="module")
def env():
    e = gym.make("CSOT/Scene-v0", obs_mode="rgbd", cameras=["agentview", "wrist", "sideview"]).unwrapped
    yield e
    e.close()


def _project(obs, cam, point):
    world_from_cam = obs[f"{cam}_extrinsics"].astype(np.float64)
    p = np.linalg.inv(world_from_cam) @ np.append(point, 1.0)
    uv = obs[f"{cam}_intrinsics"] @ (p[:3] / p[2])
    return int(round(uv[1])), int(round(uv[0])), p[2]  # row, col, depth


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_target_mask_covers_its_projected_position(env, seed):
    obs, _ = env.reset(seed=seed)
    for cam in ("agentview", "sideview"):
        row, col, depth = _project(obs, cam, env.view.pos(0))
        assert 0 <= row < 128 and 0 <= col < 128, (cam, row, col)
        window = obs[f"{cam}_mask"][max(row - 2, 0) : row + 3, max(col - 2, 0) : col + 3]
        assert (window == labels.TARGET).any(), (cam, np.unique(window))
        # depth at that pixel is the distance to the object's near surface: a little less than to its centre
        assert depth - 0.08 < obs[f"{cam}_depth"][row, col] <= depth + 1e-3


def test_masks_have_the_documented_labels_and_views_differ(env):
    obs, _ = env.reset(seed=4)
    assert set(np.unique(obs["wrist_mask"])) <= set(labels.MASK_LABELS)
    assert (obs["wrist_mask"] == labels.HAND).any(), "the fingers are always in the wrist view"
    third = set(np.unique(obs["agentview_mask"]).tolist())
    assert {labels.BACKGROUND, labels.ARM, labels.HAND, labels.TARGET} <= third
    assert not np.array_equal(obs["agentview_rgb"], obs["wrist_rgb"])
    assert not np.array_equal(obs["agentview_rgb"], obs["sideview_rgb"])


def test_images_are_upright(env):
    obs, _ = env.reset(seed=5)
    mask = obs["agentview_mask"]
    rows_arm = np.flatnonzero((mask == labels.ARM).any(axis=1))
    rows_target = np.flatnonzero((mask == labels.TARGET).any(axis=1))
    assert rows_arm.min() < rows_target.min(), "the arm towers over the table: it must appear above the objects"


def test_proprio_layout(env):
    obs, _ = env.reset(seed=6)
    p = obs["proprio"]
    assert p.shape == (labels.PROPRIO_DIM,) and p.dtype == np.float32
    np.testing.assert_allclose(p[labels.PROPRIO_LAYOUT["ee_pos"]], env.view.ee_pos(), atol=1e-6)
    assert abs(np.linalg.norm(p[labels.PROPRIO_LAYOUT["ee_quat"]]) - 1) < 1e-5
    assert 0.075 < p[labels.PROPRIO_LAYOUT["gripper_width"]][0] <= 0.081  # open at reset


def test_reset_observation_changes_with_the_model_swap_not_the_renderer(env):
    """A cheap guard against silently corrupted renders when models are swapped (the robosuite pitfall)."""
    first, _ = env.reset(seed=7)
    for s in range(8, 14):  # more object sets than the model cache holds
        env.reset(seed=s)
    again, _ = env.reset(seed=7)
    for key in ("agentview_rgb", "wrist_rgb", "agentview_mask", "agentview_depth"):
        assert np.array_equal(first[key], again[key]), key
