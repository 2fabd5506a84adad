"""Configuration of the OpenVLA baseline (Kim et al., 2024, "OpenVLA: An Open-Source Vision-Language-Action
Model"; see `modeling_openvla.py` for what is kept and what changed at this scale)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class OpenVLAConfig(BaselineConfig):
    """OpenVLA: one third-person image, one action per step as `action_dim` tokens of `n_bins` bins."""

    agent_name: ClassVar[str] = "openvla"
    description: ClassVar[str] = (
        "OpenVLA (Kim et al. 2024): SigLIP+DINOv2 patches -> projector -> Qwen3, 256-bin action tokens, autoregressive CE"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {"tiny": {}, "small": {"max_text_len": 32}}
    int_fields: ClassVar[tuple[str, ...]] = ("n_bins",)

    cameras: tuple[str, ...] = ("agentview",)
    """OpenVLA reads one third-person image."""
    chunk_size: int = 1
    """OpenVLA predicts a single action per forward (7 tokens)."""
    n_action_steps: int = 1
    """Actions executed per prediction."""
    n_bins: int = 256
    """Uniform bins per action dimension over the normalised range [-1, 1] (OpenVLA: 256)."""
    lr: float = 3e-4
    """AdamW learning rate (tiny models from scratch train faster than OpenVLA's 2e-5 fine-tuning)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        vocab = int(self.backbones["qwen3"]["vocab_size"])
        if self.n_bins >= vocab:
            raise ValueError(f"n_bins={self.n_bins}: must be below the LLM vocabulary size {vocab}")
        if self.chunk_size != 1:
            raise ValueError(f"chunk_size={self.chunk_size}: OpenVLA decodes one action per step (use openvla-oft)")
