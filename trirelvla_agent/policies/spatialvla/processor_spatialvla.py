"""SpatialVLA's inputs: the RGB baseline's, plus each camera's depth image and intrinsics (obs_mode "rgbd")."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from trirelvla_agent.policies.common.processor import Normalizer, RGBProcessor


class SpatialVLAProcessor(RGBProcessor):
    """`RGBProcessor`'s batch plus "depth" (B, V, H, W) metres and "intrinsics" (B, V, 3, 3) of the current frame."""

    def required_keys(self) -> list[str]:
        cams = self.config.cameras
        return [f"{c}_{s}" for c in cams for s in ("rgb", "depth", "intrinsics")] + ["proprio", "instruction"]

    def validate(self, obs: Mapping[str, Any], batched: bool) -> None:
        missing = [k for k in self.required_keys() if k not in obs]
        if missing:
            raise ValueError(
                f"observation lacks {missing} (SpatialVLA needs RGB, depth and camera intrinsics of cameras "
                f"{list(self.config.cameras)}, proprio and instruction; run the env with obs_mode='rgbd' and "
                "write datasets with csot-generate --depth)"
            )
        super().validate(obs, batched)
        s = self.config.image_size
        bad = []
        for cam in self.config.cameras:
            for key, tail in ((f"{cam}_depth", (s, s)), (f"{cam}_intrinsics", (3, 3))):
                shape = tuple(np.shape(obs[key]))
                if shape[-len(tail) :] != tail:
                    bad.append(f"{key} {shape} (expected (..., {', '.join(map(str, tail))}))")
        if bad:
            raise ValueError(f"wrong shape: {', '.join(bad)}")

    def __call__(self, obs: Mapping[str, Any], normalizer: Normalizer, batched: bool = True) -> dict[str, torch.Tensor]:
        batch = super().__call__(obs, normalizer, batched)
        device = normalizer.action_q01.device

        def current(key: str, frame_dims: int) -> torch.Tensor:
            x = obs[key]
            x = torch.as_tensor(np.asarray(x) if not torch.is_tensor(x) else x).to(device=device, dtype=torch.float32)
            x = x if batched else x.unsqueeze(0)
            return x[:, -1] if x.dim() == frame_dims + 2 else x  # drop a history dim: the current frame

        cams = self.config.cameras
        batch["depth"] = torch.stack([current(f"{c}_depth", 2) for c in cams], dim=1)  # (B, V, H, W)
        batch["intrinsics"] = torch.stack([current(f"{c}_intrinsics", 2) for c in cams], dim=1)  # (B, V, 3, 3)
        return batch
