"""Configuration of the Diffusion Policy baseline (Chi et al., 2023, "Diffusion Policy: Visuomotor Policy
Learning via Action Diffusion"; see `modeling_diffusion_policy.py`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class DiffusionConfig(BaselineConfig):
    """CNN-based Diffusion Policy: To observation frames, a horizon of `chunk_size` actions, `n_action_steps` run."""

    agent_name: ClassVar[str] = "diffusion-policy"
    description: ClassVar[str] = (
        "Diffusion Policy (Chi et al. 2023): CNN encoders + FiLM 1D U-Net denoiser, DDPM training, DDIM sampling, EMA"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {
        "tiny": {},
        "small": {"down_dims": (64, 128, 256), "vision_channels": 32, "vision_dim": 128},
    }
    int_fields: ClassVar[tuple[str, ...]] = (
        "vision_channels", "vision_dim", "keypoints", "kernel_size", "n_groups", "step_embed_dim", "lang_dim",
        "num_train_timesteps", "num_inference_steps",
    )  # fmt: skip

    chunk_size: int = 16
    """Prediction horizon Tp (actions denoised together); a multiple of 2^(len(down_dims) - 1)."""
    n_action_steps: int = 8
    """Action horizon Ta executed before replanning."""
    obs_horizon: int = 2
    """Observation horizon To."""
    vision_channels: int = 16
    """Channels of the first stage of the per-camera ResNet-style encoder (GroupNorm, no BatchNorm)."""
    vision_dim: int = 64
    """Feature size per camera and frame after the spatial-softmax keypoints."""
    keypoints: int = 32
    """Spatial-softmax keypoints of each camera's encoder."""
    down_dims: tuple[int, ...] = (32, 64, 128)
    """Channels of the U-Net levels (Diffusion Policy: 256, 512, 1024)."""
    kernel_size: int = 5
    """1D convolution kernel of the U-Net."""
    n_groups: int = 8
    """GroupNorm groups of the U-Net blocks."""
    step_embed_dim: int = 64
    """Diffusion-step embedding size."""
    lang_dim: int = 32
    """Instruction embedding size appended to the global condition (the original is single-task)."""
    num_train_timesteps: int = 100
    """DDPM training steps (squared-cosine schedule)."""
    num_inference_steps: int = 10
    """DDIM steps at inference."""
    use_ema: bool = True
    """Act with the EMA weights."""
    ema_power: float = 0.75
    """Power of the EMA decay warm-up 1 - (1 + step)^-power."""
    ema_max_decay: float = 0.9999
    """Largest EMA decay."""
    lr: float = 1e-4
    """AdamW learning rate (Diffusion Policy's)."""
    weight_decay: float = 1e-6
    """AdamW weight decay (Diffusion Policy's)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        self.down_dims = tuple(int(d) for d in self.down_dims)
        if not self.down_dims or min(self.down_dims) < self.n_groups or any(d % self.n_groups for d in self.down_dims):
            raise ValueError(f"down_dims={self.down_dims}: non-empty, each a multiple of n_groups={self.n_groups}")
        if self.chunk_size % 2 ** (len(self.down_dims) - 1):
            raise ValueError(f"chunk_size={self.chunk_size}: must be divisible by 2^{len(self.down_dims) - 1}")
        if self.num_train_timesteps % self.num_inference_steps:
            raise ValueError(
                f"num_inference_steps={self.num_inference_steps} must divide num_train_timesteps="
                f"{self.num_train_timesteps}"
            )
        if not 0.0 < self.ema_max_decay < 1.0:
            raise ValueError(f"ema_max_decay={self.ema_max_decay}: must be in (0, 1)")
