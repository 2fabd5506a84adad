"""Configuration of the OpenVLA-OFT baseline (Kim, Finn & Liang, 2025, "Fine-Tuning Vision-Language-Action
Models: Optimizing Speed and Success"; see `modeling_openvla_oft.py`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class OpenVLAOFTConfig(BaselineConfig):
    """OpenVLA-OFT: third-person + wrist views, proprio token, chunk_size x action_dim parallel action slots."""

    agent_name: ClassVar[str] = "openvla-oft"
    description: ClassVar[str] = (
        "OpenVLA-OFT (Kim et al. 2025): OpenVLA tokens, parallel decoding of an action chunk, L1 regression"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {"tiny": {}, "small": {"max_text_len": 32}}
    int_fields: ClassVar[tuple[str, ...]] = ("head_dim",)

    use_proprio: bool = True
    """Project proprioception into one LLM token (OFT's proprio projector)."""
    head_dim: int = 128
    """Width of the MLP action head that maps the action slots' hidden states to actions."""
    lr: float = 3e-4
    """AdamW learning rate."""
