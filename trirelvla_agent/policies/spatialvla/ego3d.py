"""SpatialVLA's Ego3D position encoding: every patch's 3D position in its camera's egocentric frame, back-projected
from the depth image with the pinhole intrinsics (no extrinsics: no robot-camera calibration is needed), embedded
with sin/cos features and an MLP and added to the patch features."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def ego3d_positions(depth: torch.Tensor, K: torch.Tensor, grid: int, max_depth: float = 5.0) -> torch.Tensor:
    """Camera-frame 3D position (OpenCV axes: x right, y down, z forward) of each patch centre.

    Args:
        depth: (B, V, H, W) metres; non-finite or larger values are clipped to `max_depth`.
        K: (B, V, 3, 3) pinhole intrinsics in pixels.
        grid: Patches per side (the vision encoder's grid).
    Returns:
        (B, V * grid * grid, 3): row-major over each view's grid, views concatenated; the patch's depth is the
        mean depth of its pixels, its pixel the patch centre.
    """
    if depth.dim() != 4 or K.shape != (*depth.shape[:2], 3, 3):
        raise ValueError(
            f"depth {tuple(depth.shape)} and intrinsics {tuple(K.shape)}: expected (B, V, H, W), (B, V, 3, 3)"
        )
    B, V, H, W = depth.shape
    d = torch.nan_to_num(depth, nan=max_depth, posinf=max_depth, neginf=0.0).clamp(0.0, max_depth)
    z = F.adaptive_avg_pool2d(d.reshape(B * V, 1, H, W), grid).reshape(B, V, grid * grid)  # (B, V, P)
    idx = torch.arange(grid, device=depth.device, dtype=depth.dtype)
    u = ((idx + 0.5) * W / grid - 0.5).repeat(grid)  # (P,) column of each patch centre
    v = ((idx + 0.5) * H / grid - 0.5).repeat_interleave(grid)  # (P,) row of each patch centre
    fx, fy, cx, cy = K[..., 0, 0, None], K[..., 1, 1, None], K[..., 0, 2, None], K[..., 1, 2, None]  # (B, V, 1)
    xyz = torch.stack([(u - cx) / fx * z, (v - cy) / fy * z, z], dim=-1)  # (B, V, P, 3)
    return xyz.reshape(B, V * grid * grid, 3)


class Ego3DEncoding(nn.Module):
    """(..., 3) metres -> (..., dim): [xyz || sin(2^k pi xyz) || cos(2^k pi xyz)] through a 2-layer MLP."""

    def __init__(self, dim: int, n_freq: int = 6) -> None:
        super().__init__()
        self.register_buffer("freqs", (2.0 ** torch.arange(n_freq)) * math.pi, persistent=False)
        self.mlp = nn.Sequential(nn.Linear(3 + 6 * n_freq, dim), nn.GELU(), nn.Linear(dim, dim))

    def forward(self, xyz: torch.Tensor) -> torch.Tensor:
        ang = xyz.unsqueeze(-1) * self.freqs  # (..., 3, n_freq)
        return self.mlp(torch.cat([xyz, ang.sin().flatten(-2), ang.cos().flatten(-2)], dim=-1))
