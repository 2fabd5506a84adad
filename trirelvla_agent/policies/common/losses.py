"""Action losses shared by the policies."""

from __future__ import annotations

import torch


def l1_action_loss(pred: torch.Tensor, target: torch.Tensor, is_pad: torch.Tensor | None) -> torch.Tensor:
    """L1 over the chunk, padded steps excluded. pred, target: (B, T, A); is_pad: (B, T) True where padding."""
    err = (pred - target).abs()
    if is_pad is None:
        return err.mean()
    keep = (~is_pad.bool()).unsqueeze(-1).to(err.dtype)
    return (err * keep).sum() / (keep.sum() * err.shape[-1]).clamp_min(1.0)
