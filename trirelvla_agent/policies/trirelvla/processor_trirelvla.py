"""Pre-processing of TriRelVLA (paper §3.1 inputs, §4 normalisation).

`TriRelVLAProcessor` turns observations as the environment gives them (a flat dict of numpy arrays, or a batch of
them from the dataset) into model tensors: views stacked as (B, V, 3, H, W) in [0, 1], depth, camera parameters,
tokenized instruction, normalised proprioception. It names any missing key or wrong image size. Masks are optional
(training supervision only). The normalisation (`Normalizer`: action q01/q99 and proprio mean/std as buffers, so
they are saved in the checkpoint's safetensors) and the tokenization are those of
`trirelvla_agent.policies.common.processor`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from trirelvla_agent.policies.common.processor import Normalizer, ObservationProcessor

VIEW_SUFFIXES = ("rgb", "depth", "intrinsics", "extrinsics")


class TriRelVLAProcessor(ObservationProcessor):
    """Observation dict (batched or not) -> model batch with depth and camera parameters (obs_mode "rgbd")."""

    def required_keys(self) -> list[str]:
        keys = [f"{cam}_{s}" for cam in self.config.cameras for s in VIEW_SUFFIXES]
        return keys + ["proprio", "instruction"]

    def validate(self, obs: Mapping[str, Any], batched: bool) -> None:
        """Raise ValueError naming missing keys or images of the wrong size."""
        missing = [k for k in self.required_keys() if k not in obs]
        if missing:
            raise ValueError(
                f"observation lacks {missing} (TriRelVLA needs RGB, depth and camera intrinsics/"
                f"extrinsics of cameras {list(self.config.cameras)}, proprio and instruction; "
                "run the env with obs_mode='rgbd')"
            )
        s = self.config.image_size
        lead = 1 if batched else 0
        bad = []
        for cam in self.config.cameras:
            for key, tail in ((f"{cam}_rgb", (s, s, 3)), (f"{cam}_depth", (s, s))):
                shape = tuple(np.shape(obs[key]))[lead:]
                if shape != tail:
                    bad.append(f"{key} {shape} (expected {tail})")
            mk = f"{cam}_mask"
            if mk in obs and tuple(np.shape(obs[mk]))[lead:] != (s, s):
                bad.append(f"{mk} {tuple(np.shape(obs[mk]))[lead:]} (expected {(s, s)})")
        if bad:
            raise ValueError(f"wrong image size: {', '.join(bad)}; this model takes {s}x{s} images")

    def __call__(self, obs: Mapping[str, Any], normalizer: Normalizer, batched: bool = True) -> dict[str, torch.Tensor]:
        self.validate(obs, batched)
        device = normalizer.action_q01.device

        def t(x: Any, dtype: torch.dtype = torch.float32) -> torch.Tensor:
            x = torch.as_tensor(np.asarray(x) if not torch.is_tensor(x) else x)
            x = x if batched else x.unsqueeze(0)
            return x.to(device=device, dtype=dtype)

        cams = self.config.cameras
        rgb = torch.stack([t(obs[f"{c}_rgb"], torch.uint8) for c in cams], dim=1)  # (B, V, H, W, 3)
        batch = {
            "images": rgb.permute(0, 1, 4, 2, 3).float() / 255.0,  # (B, V, 3, H, W)
            "depth": torch.stack([t(obs[f"{c}_depth"]) for c in cams], dim=1),  # (B, V, H, W)
            "intrinsics": torch.stack([t(obs[f"{c}_intrinsics"]) for c in cams], dim=1),  # (B, V, 3, 3)
            "extrinsics": torch.stack([t(obs[f"{c}_extrinsics"]) for c in cams], dim=1),  # (B, V, 4, 4)
            "proprio": t(obs["proprio"]),  # (B, 15) raw
        }
        batch["proprio_norm"] = normalizer.normalize_proprio(batch["proprio"])
        instr = obs["instruction"]
        instr = [instr] if isinstance(instr, str) else list(instr)
        batch["input_ids"], batch["attention_mask"] = self.tokenize(instr, device)
        if all(f"{c}_mask" in obs for c in cams):
            batch["masks"] = torch.stack([t(obs[f"{c}_mask"], torch.uint8) for c in cams], dim=1)  # (B, V, H, W)
        if "actions" in obs:
            batch["actions"] = normalizer.normalize_actions(t(obs["actions"]))  # (B, T, 7)
            if "action_is_pad" in obs:
                batch["action_is_pad"] = t(obs["action_is_pad"], torch.bool)
        return batch
