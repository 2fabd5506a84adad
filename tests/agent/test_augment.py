"""Random-shift augmentation: images, depth, masks and intrinsics of a camera move together."""

import pytest
import torch

from trirelvla_agent.train.augment import RandomShift


def _batch(b: int = 3, h: int = 16, w: int = 16, history: bool = False) -> dict:
    g = torch.Generator().manual_seed(0)
    lead = (b, 2) if history else (b,)
    K = torch.tensor([[20.0, 0.0, 7.5], [0.0, 20.0, 7.5], [0.0, 0.0, 1.0]]).expand(*lead, 3, 3).clone()
    return {
        "agentview_rgb": torch.randint(0, 255, (*lead, h, w, 3), generator=g, dtype=torch.uint8),
        "agentview_depth": torch.rand(*lead, h, w, generator=g) + 0.5,
        "agentview_mask": torch.randint(0, 5, (*lead, h, w), generator=g, dtype=torch.uint8),
        "agentview_intrinsics": K,
        "wrist_rgb": torch.randint(0, 255, (*lead, h, w, 3), generator=g, dtype=torch.uint8),
        "proprio": torch.zeros(*lead, 15),
        "instruction": ["a"] * b,
    }


def _offset(orig: torch.Tensor, shifted: torch.Tensor, pad: int) -> tuple[int, int]:
    """The (dx, dy) for which the interior of `shifted` equals `orig` moved by it (H, W[, C] arrays)."""
    h, w = orig.shape[:2]
    for dy in range(-pad, pad + 1):
        for dx in range(-pad, pad + 1):
            a = shifted[pad : h - pad, pad : w - pad]
            b = orig[pad - dy : h - pad - dy, pad - dx : w - pad - dx]
            if torch.equal(a, b):
                return dx, dy
    raise AssertionError("no offset explains the shifted image")


@pytest.mark.parametrize("history", [False, True])
def test_keys_of_one_camera_move_together_and_intrinsics_follow(history):
    batch, pad = _batch(history=history), 3
    out = RandomShift(pad)(batch, torch.Generator().manual_seed(1))
    offsets = set()
    for i in range(3):
        idx = (i, 1) if history else (i,)
        d = _offset(batch["agentview_rgb"][idx], out["agentview_rgb"][idx], pad)
        assert _offset(batch["agentview_depth"][idx], out["agentview_depth"][idx], pad) == d
        assert _offset(batch["agentview_mask"][idx], out["agentview_mask"][idx], pad) == d
        K0, K1 = batch["agentview_intrinsics"][idx], out["agentview_intrinsics"][idx]
        assert K1[0, 2] - K0[0, 2] == d[0] and K1[1, 2] - K0[1, 2] == d[1]
        assert torch.equal(K1[:2, :2], K0[:2, :2])
        if history:  # every frame of the history moves by the same offset
            first = out["agentview_rgb"][i, 0]
            assert _offset(batch["agentview_rgb"][i, 0], first, pad) == d
        offsets.add(d)
    assert len(offsets) > 1, "samples should get different shifts"
    assert out["agentview_rgb"].dtype == torch.uint8 and out["agentview_rgb"].shape == batch["agentview_rgb"].shape
    assert out["proprio"] is batch["proprio"] and out["instruction"] is batch["instruction"]
    assert torch.equal(batch["agentview_intrinsics"], _batch(history=history)["agentview_intrinsics"])  # no in-place


def test_shifted_depth_back_projects_to_the_same_camera_points():
    batch = _batch(b=1)
    out = RandomShift(4)(batch, torch.Generator().manual_seed(3))
    dx, dy = _offset(batch["agentview_depth"][0], out["agentview_depth"][0], 4)

    def point(depth, K, u, v):
        z = depth[v, u]
        return torch.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z])

    p0 = point(batch["agentview_depth"][0], batch["agentview_intrinsics"][0], 8, 8)
    p1 = point(out["agentview_depth"][0], out["agentview_intrinsics"][0], 8 + dx, 8 + dy)
    torch.testing.assert_close(p0, p1)


def test_zero_pad_is_the_identity_and_seeded_shifts_repeat():
    batch = _batch()
    assert RandomShift(0)(batch) is batch
    a = RandomShift(2)(batch, torch.Generator().manual_seed(5))
    b = RandomShift(2)(batch, torch.Generator().manual_seed(5))
    assert all(torch.equal(a[k], b[k]) for k in a if torch.is_tensor(a[k]))
    with pytest.raises(ValueError, match="pad=-1"):
        RandomShift(-1)
