"""Pre- and post-processing of TriRelVLA (paper §3.1 inputs, §4 normalisation).

`TriRelVLAProcessor` turns observations as the environment gives them (a flat dict of numpy arrays, or a batch of
them from the dataset) into model tensors: views stacked as (B, V, 3, H, W) in [0, 1], depth, camera parameters,
tokenized instruction, normalised proprioception. It names any missing key or wrong image size. Masks are optional
(training supervision only). `Normalizer` holds the action q01/q99 and proprio mean/std as buffers, so they are
saved in the checkpoint's safetensors; actions map to [-1, 1] except the gripper, left as is.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import nn

from trirelvla_agent.policies.trirelvla.configuration_trirelvla import TriRelVLAConfig

GRIPPER_INDEX = 6
VIEW_SUFFIXES = ("rgb", "depth", "intrinsics", "extrinsics")


class Normalizer(nn.Module):
    """Action q01/q99 -> [-1, 1] (gripper unchanged) and proprio z-scoring, with stats as buffers."""

    def __init__(self, action_dim: int, proprio_dim: int) -> None:
        super().__init__()
        self.register_buffer("action_q01", -torch.ones(action_dim))
        self.register_buffer("action_q99", torch.ones(action_dim))
        self.register_buffer("proprio_mean", torch.zeros(proprio_dim))
        self.register_buffer("proprio_std", torch.ones(proprio_dim))

    def set_stats(self, stats: Mapping[str, Mapping[str, Any]]) -> None:
        """`stats` as the dataset reader gives them: {"actions": {"q01", "q99", ...}, "proprio": {"mean", "std"}}."""
        with torch.no_grad():
            self.action_q01.copy_(torch.as_tensor(np.asarray(stats["actions"]["q01"]), dtype=torch.float32))
            self.action_q99.copy_(torch.as_tensor(np.asarray(stats["actions"]["q99"]), dtype=torch.float32))
            self.proprio_mean.copy_(torch.as_tensor(np.asarray(stats["proprio"]["mean"]), dtype=torch.float32))
            self.proprio_std.copy_(torch.as_tensor(np.asarray(stats["proprio"]["std"]), dtype=torch.float32))

    def stats_dict(self) -> dict[str, dict[str, list[float]]]:
        return {
            "actions": {"q01": self.action_q01.tolist(), "q99": self.action_q99.tolist()},
            "proprio": {"mean": self.proprio_mean.tolist(), "std": self.proprio_std.tolist()},
        }

    def _span(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        lo, hi = self.action_q01, self.action_q99
        ok = (hi - lo) > 1e-6  # a constant dimension maps to 0 and back to its value
        return lo, torch.where(ok, hi - lo, torch.ones_like(lo)), ok

    def normalize_actions(self, a: torch.Tensor) -> torch.Tensor:
        lo, span, ok = self._span()
        out = torch.where(ok, (2.0 * (a - lo) / span - 1.0).clamp(-1.0, 1.0), torch.zeros_like(a))
        out[..., GRIPPER_INDEX] = a[..., GRIPPER_INDEX]
        return out

    def unnormalize_actions(self, a: torch.Tensor) -> torch.Tensor:
        lo, span, ok = self._span()
        out = torch.where(ok, (a + 1.0) / 2.0 * span + lo, lo.expand_as(a))
        out[..., GRIPPER_INDEX] = a[..., GRIPPER_INDEX]
        return out.clamp(-1.0, 1.0)

    def normalize_proprio(self, p: torch.Tensor) -> torch.Tensor:
        return (p - self.proprio_mean) / self.proprio_std.clamp_min(1e-6)


class TriRelVLAProcessor:
    """Observation dict (batched or not) -> model batch; tokenization is cached per instruction."""

    def __init__(self, config: TriRelVLAConfig, tokenizer: Any) -> None:
        self.config = config
        self.tokenizer = tokenizer
        self._token_cache: dict[str, tuple[list[int], list[int]]] = {}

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

    def tokenize(self, instructions: list[str], device: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
        """Left-padded ids and attention mask (B, L) of at most `max_text_len` tokens."""
        L = self.config.max_text_len
        ids, masks = [], []
        for text in instructions:
            if text not in self._token_cache:
                tok = self.tokenizer(text, truncation=True, max_length=L, add_special_tokens=True)["input_ids"]
                pad = [self.tokenizer.pad_token_id] * (L - len(tok))
                self._token_cache[text] = (pad + list(tok), [0] * len(pad) + [1] * len(tok))
            i, m = self._token_cache[text]
            ids.append(i)
            masks.append(m)
        return torch.tensor(ids, device=device), torch.tensor(masks, device=device)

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
