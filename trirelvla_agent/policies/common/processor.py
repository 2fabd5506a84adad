"""Observations -> model tensors, and the action / proprio normalisation every imitation policy uses.

- `Normalizer`: action q01/q99 -> [-1, 1] (the gripper left as is) and proprio z-scoring, the statistics held as
  buffers so that they are saved in the checkpoint's safetensors.
- `ObservationProcessor`: the base of a policy's processor: which observation keys it needs, their validation
  (naming any missing key or wrong image size) and the cached, left-padded tokenization of the instruction.
- `RGBProcessor`: RGB views, proprioception and the instruction (the image baselines), with an optional history
  dimension: dataset windows give (B, To, ...) arrays; a single env frame (or a batch without history) is
  repeated To times, as Diffusion Policy pads the start of an episode.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import nn

GRIPPER_INDEX = 6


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


class ObservationProcessor(abc.ABC):
    """Observation dict (batched or not) -> model batch; tokenization is cached per instruction.

    `config` needs `cameras`, `image_size` and `max_text_len`.
    """

    def __init__(self, config: Any, tokenizer: Any) -> None:
        self.config = config
        self.tokenizer = tokenizer
        self._token_cache: dict[str, tuple[list[int], list[int]]] = {}

    @abc.abstractmethod
    def required_keys(self) -> list[str]:
        """Observation keys the policy reads (`instruction` among them)."""

    @abc.abstractmethod
    def validate(self, obs: Mapping[str, Any], batched: bool) -> None:
        """Raise ValueError naming missing keys or images of the wrong size."""

    @abc.abstractmethod
    def __call__(self, obs: Mapping[str, Any], normalizer: Normalizer, batched: bool = True) -> dict[str, torch.Tensor]:
        """The model batch of `obs` (a dataset batch, or one env observation with `batched=False`)."""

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


class RGBProcessor(ObservationProcessor):
    """Observation dict (batched or not) -> {"images" (B, To, V, 3, H, W) in [0, 1], "proprio_norm" (B, To, P),
    "input_ids" / "attention_mask" (B, L), "actions" (B, T, 7) normalised, "action_is_pad" (B, T)}.

    `config` also needs `obs_horizon`.
    """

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
