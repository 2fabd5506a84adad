"""Random-shift augmentation of a training batch that keeps depth, masks and camera intrinsics consistent.

Each camera of each sample is translated by an integer offset (dx, dy) drawn uniformly from [-pad, pad]
(DrQ's "pad by replication, then crop" shift): every image-like key of that camera (`<cam>_rgb`, `<cam>_depth`,
`<cam>_mask`) moves by the same offset, over all frames of an observation history, and the principal point of
`<cam>_intrinsics` moves with it (cx += dx, cy += dy), so back-projecting the shifted depth with the shifted
intrinsics gives the same camera-frame points. Extrinsics are unchanged: the camera did not move.
"""

from __future__ import annotations

import torch

IMAGE_SUFFIXES = ("_rgb", "_depth", "_mask")
"""Per-camera keys shifted as images; `<cam>_rgb` is (..., H, W, 3), depth and mask (..., H, W)."""


def _cameras(batch: dict[str, object]) -> list[str]:
    return sorted({k[: -len(s)] for k in batch for s in IMAGE_SUFFIXES if k.endswith(s) and torch.is_tensor(batch[k])})


def _shift(x: torch.Tensor, iy: torch.Tensor, ix: torch.Tensor, channels_last: bool) -> torch.Tensor:
    """x (B, [T,] H, W[, C]) gathered at rows iy (B, H) and columns ix (B, W) of each sample."""
    b = x.shape[0]
    spatial_end = x.dim() - (1 if channels_last else 0)
    lead = x.shape[1 : spatial_end - 2]  # history dims between batch and (H, W)
    flat = x.reshape(b, -1, *x.shape[spatial_end - 2 :])  # (B, T, H, W[, C])
    bi = torch.arange(b)[:, None, None]
    out = flat.permute(0, 2, 3, 1, *range(4, flat.dim()))[bi, iy[:, :, None], ix[:, None, :]]  # (B, H, W, T[, C])
    out = out.permute(0, 3, 1, 2, *range(4, out.dim()))
    return out.reshape(b, *lead, *out.shape[2:])


class RandomShift:
    """Shift every camera of a batch by up to `pad` pixels (see the module docstring); pad 0 is the identity.

    Args:
        pad: Largest shift in pixels along each image axis.
    """

    def __init__(self, pad: int = 4) -> None:
        if pad < 0:
            raise ValueError(f"pad={pad}: must be >= 0")
        self.pad = pad

    def __call__(self, batch: dict[str, object], generator: torch.Generator | None = None) -> dict[str, object]:
        """A new batch dict with the image keys shifted; other entries are passed through unchanged."""
        if self.pad == 0:
            return batch
        out = dict(batch)
        for cam in _cameras(batch):
            keys = [cam + s for s in IMAGE_SUFFIXES if torch.is_tensor(batch.get(cam + s))]
            ref = batch[keys[0]]
            assert torch.is_tensor(ref)
            b = ref.shape[0]
            h, w = (ref.shape[-3], ref.shape[-2]) if keys[0].endswith("_rgb") else (ref.shape[-2], ref.shape[-1])
            d = torch.randint(-self.pad, self.pad + 1, (b, 2), generator=generator)  # (dx, dy)
            # output pixel (y, x) shows input pixel (y - dy, x - dx), clamped at the border (replication)
            iy = (torch.arange(h)[None, :] - d[:, 1:2]).clamp(0, h - 1)
            ix = (torch.arange(w)[None, :] - d[:, 0:1]).clamp(0, w - 1)
            for k in keys:
                out[k] = _shift(batch[k], iy, ix, channels_last=k.endswith("_rgb"))  # type: ignore[arg-type]
            intr = batch.get(f"{cam}_intrinsics")
            if torch.is_tensor(intr):
                intr = intr.clone()
                shape = (b,) + (1,) * (intr.dim() - 3)
                intr[..., 0, 2] += d[:, 0].reshape(shape).to(intr.dtype)
                intr[..., 1, 2] += d[:, 1].reshape(shape).to(intr.dtype)
                out[f"{cam}_intrinsics"] = intr
        return out
