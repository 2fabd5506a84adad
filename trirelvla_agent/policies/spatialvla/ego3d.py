"""SpatialVLA's Ego3D position encoding: every patch's 3D position in its camera's egocentric frame, back-projected
from the depth image with the pinhole intrinsics (no extrinsics: no robot-camera calibration is needed), embedded
with sin/cos features and an MLP and added to the patch features."""

from __future__ import annotations

import torch

from trirelvla_agent.policies.common.geometry import FourierPosition3D, patch_centres_camera

Ego3DEncoding = FourierPosition3D
"""(..., 3) metres -> (..., dim): [xyz || sin(2^k pi xyz) || cos(2^k pi xyz)] through a 2-layer MLP."""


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
    B, V = depth.shape[:2]
    d = torch.nan_to_num(depth, nan=max_depth, posinf=max_depth, neginf=0.0).clamp(0.0, max_depth)
    return patch_centres_camera(d, K, grid).reshape(B, V * grid * grid, 3)
