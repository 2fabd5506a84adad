"""Patch geometry shared by the depth-reading policies: back-projection of patch centres and their 3D encoding."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def patch_centres_camera(depth: torch.Tensor, K: torch.Tensor, grid: int) -> torch.Tensor:
    """Camera-frame 3D position (OpenCV axes: x right, y down, z forward) of each patch centre.

    Args:
        depth: (B, V, H, W) metres. K: (B, V, 3, 3) pinhole intrinsics in pixels. grid: patches per side.
    Returns:
        (B, V, grid * grid, 3), row-major over each view's grid; a patch's depth is the mean of its pixels', its
        pixel the patch centre.
    """
    B, V, H, W = depth.shape
    z = F.adaptive_avg_pool2d(depth.reshape(B * V, 1, H, W), grid).reshape(B, V, grid * grid)  # (B, V, P)
    idx = torch.arange(grid, device=depth.device, dtype=depth.dtype)
    u = ((idx + 0.5) * W / grid - 0.5).repeat(grid)  # (P,) column coordinate of each patch centre
    v = ((idx + 0.5) * H / grid - 0.5).repeat_interleave(grid)  # (P,) row coordinate
    fx, fy = K[..., 0, 0, None], K[..., 1, 1, None]  # (B, V, 1)
    cx, cy = K[..., 0, 2, None], K[..., 1, 2, None]
    return torch.stack([(u - cx) / fx * z, (v - cy) / fy * z, z], dim=-1)  # (B, V, P, 3)


class FourierPosition3D(nn.Module):
    """Embeds xyz (m) with sin/cos features and an MLP: (..., 3) -> (..., D)."""

    def __init__(self, dim: int, n_freq: int = 6) -> None:
        super().__init__()
        self.register_buffer("freqs", (2.0 ** torch.arange(n_freq)) * math.pi, persistent=False)
        self.mlp = nn.Sequential(nn.Linear(3 + 6 * n_freq, dim), nn.GELU(), nn.Linear(dim, dim))

    def forward(self, xyz: torch.Tensor) -> torch.Tensor:
        ang = xyz[..., None] * self.freqs  # (..., 3, n_freq)
        feats = torch.cat([xyz, ang.sin().flatten(-2), ang.cos().flatten(-2)], dim=-1)
        return self.mlp(feats)
