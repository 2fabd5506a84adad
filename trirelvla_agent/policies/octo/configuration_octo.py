"""Configuration of the Octo baseline (Octo Model Team, 2024, "Octo: An Open-Source Generalist Robot Policy";
see `modeling_octo.py`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class OctoConfig(BaselineConfig):
    """Octo: task tokens, per-frame observation tokens and readout tokens in one block-causal transformer."""

    agent_name: ClassVar[str] = "octo"
    description: ClassVar[str] = (
        "Octo (Octo Model Team 2024): block-causal transformer over task/observation/readout tokens, diffusion head"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {
        "tiny": {},
        "small": {"d_model": 128, "layers": 4, "heads": 4, "patch_size": 16, "head_dim": 256},
    }
    int_fields: ClassVar[tuple[str, ...]] = (
        "d_model", "layers", "heads", "patch_size", "n_readouts", "head_dim", "head_blocks", "diffusion_steps",
    )  # fmt: skip

    chunk_size: int = 4
    """Actions predicted per readout (Octo: 4)."""
    n_action_steps: int = 4
    """Actions executed per prediction."""
    obs_horizon: int = 2
    """Frames in the observation window (Octo: 2)."""
    d_model: int = 64
    """Transformer width (Octo-Small: 384)."""
    layers: int = 2
    """Transformer layers (Octo-Small: 12)."""
    heads: int = 2
    """Attention heads."""
    patch_size: int = 32
    """Pixels per side of an image patch token after the conv stem (Octo: 16 at 256 px)."""
    n_readouts: int = 1
    """Readout tokens per frame."""
    use_proprio: bool = True
    """Add one proprioception token per frame."""
    head_dim: int = 128
    """Width of the diffusion head's MLP-ResNet."""
    head_blocks: int = 3
    """Residual blocks of the diffusion head (Octo: 3)."""
    diffusion_steps: int = 20
    """DDPM steps of the action head, at training and inference (Octo: 20)."""
    lr: float = 3e-4
    """AdamW learning rate (Octo: 3e-4)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.d_model % self.heads:
            raise ValueError(f"d_model={self.d_model} is not divisible by heads={self.heads}")
        if self.image_size % self.patch_size:
            raise ValueError(f"patch_size={self.patch_size} does not divide image_size={self.image_size}")
