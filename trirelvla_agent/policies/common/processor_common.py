"""RGB observation -> tensors for every image baseline, on top of TriRelVLA's processor (paper §3.1 inputs).

`BaselineProcessor` is `TriRelVLAProcessor` (same cached WordPiece tokenization, left padding, the same
`Normalizer` with action q01/q99 and proprio mean/std) without depth or camera parameters: the baselines read
RGB views, proprioception and the instruction. With `obs_horizon` > 1 it also takes a history dimension:
dataset windows give (B, To, ...) arrays; a single env frame (or a batch without history) is repeated To times,
as Diffusion Policy pads the start of an episode.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from trirelvla_agent.policies.trirelvla.processor_trirelvla import Normalizer, TriRelVLAProcessor

__all__ = ["BaselineProcessor", "Normalizer"]


class BaselineProcessor(TriRelVLAProcessor):
    """Observation dict (batched or not) -> {"images" (B, To, V, 3, H, W) in [0, 1], "proprio_norm" (B, To, P),
    "input_ids" / "attention_mask" (B, L), "actions" (B, T, 7) normalised, "action_is_pad" (B, T)}."""

    def required_keys(self) -> list[str]:
        return [f"{cam}_rgb" for cam in self.config.cameras] + ["proprio", "instruction"]

    def validate(self, obs: Mapping[str, Any], batched: bool) -> None:
        missing = [k for k in self.required_keys() if k not in obs]
        if missing:
            raise ValueError(
                f"observation lacks {missing} (this baseline needs RGB of cameras {list(self.config.cameras)}, "
                "proprio and instruction)"
            )
        s = self.config.image_size
        bad = []
        for cam in self.config.cameras:
            shape = tuple(np.shape(obs[f"{cam}_rgb"]))
            if shape[-3:] != (s, s, 3):
                bad.append(f"{cam}_rgb {shape}")
        if bad:
            raise ValueError(f"wrong image size: {', '.join(bad)}; this model takes {s}x{s}x3 images")

    def __call__(self, obs: Mapping[str, Any], normalizer: Normalizer, batched: bool = True) -> dict[str, torch.Tensor]:
        self.validate(obs, batched)
        device = normalizer.action_q01.device
        To = self.config.obs_horizon

        def t(x: Any, dtype: torch.dtype, frame_dims: int) -> torch.Tensor:
            x = torch.as_tensor(np.asarray(x) if not torch.is_tensor(x) else x).to(device=device, dtype=dtype)
            x = x if batched else x.unsqueeze(0)
            if x.dim() == frame_dims + 1:  # no history dim: (B, ...) -> (B, To, ...)
                x = x.unsqueeze(1).expand(-1, To, *x.shape[1:])
            return x[:, -To:]  # the last To frames

        cam0 = obs[f"{self.config.cameras[0]}_rgb"]
        history = np.ndim(cam0) == 3 + int(batched) + 1  # the input came with a history dim
        rgb = torch.stack([t(obs[f"{c}_rgb"], torch.uint8, 3) for c in self.config.cameras], dim=2)  # (B,To,V,H,W,3)
        batch = {
            "images": rgb.permute(0, 1, 2, 5, 3, 4).float() / 255.0,  # (B, To, V, 3, H, W)
            "proprio_norm": normalizer.normalize_proprio(t(obs["proprio"], torch.float32, 1)),  # (B, To, P)
            "has_history": torch.tensor(bool(history or To == 1), device=device),  # False: frames repeated
        }
        instr = obs["instruction"]
        instr = [instr] if isinstance(instr, str) else list(instr)
        batch["input_ids"], batch["attention_mask"] = self.tokenize(instr, device)  # (B, L)
        if "actions" in obs:
            a = torch.as_tensor(np.asarray(obs["actions"]) if not torch.is_tensor(obs["actions"]) else obs["actions"])
            a = a.to(device=device, dtype=torch.float32)
            batch["actions"] = normalizer.normalize_actions(a if batched else a.unsqueeze(0))  # (B, T, 7)
            if "action_is_pad" in obs:
                pad = torch.as_tensor(np.asarray(obs["action_is_pad"])).to(device=device, dtype=torch.bool)
                batch["action_is_pad"] = pad if batched else pad.unsqueeze(0)
        return batch
