"""Configuration of the CoA-VLA baseline (Li et al., 2025, "Improving Vision-Language-Action Models via
Chain-of-Affordance"; see `modeling_coa_vla.py`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class CoAVLAConfig(BaselineConfig):
    """CoA-VLA: object -> grasp -> spatial -> movement affordances, in sequence, as tokens of the action head."""

    agent_name: ClassVar[str] = "coa-vla"
    description: ClassVar[str] = (
        "CoA-VLA (Li et al. 2025): chain of object/grasp/spatial/movement affordances fed as tokens to the action head"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {
        "tiny": {},
        "small": {"chain_dim": 128, "action_head_dim": 128},
    }
    int_fields: ClassVar[tuple[str, ...]] = ("chain_dim", "chain_heads", "action_head_dim")

    chain_dim: int = 64
    """Width of the affordance chain's stages."""
    chain_heads: int = 2
    """Attention heads of each chain stage's read of the VLM states."""
    action_head_dim: int = 64
    """Width of the action-chunk head that reads the VLM states and the affordance tokens."""
    affordance_weight: float = 1.0
    """Weight of the sum of the affordance losses next to the action loss (0: the chain is unsupervised)."""
    position_scale: float = 5.0
    """Positions (m) are multiplied by this in the affordance losses (the workspace is ~0.6 m across)."""
    lr: float = 3e-4
    """AdamW learning rate."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.chain_dim % self.chain_heads:
            raise ValueError(f"chain_dim={self.chain_dim} is not divisible by chain_heads={self.chain_heads}")
        if self.affordance_weight < 0 or self.position_scale <= 0:
            raise ValueError(
                f"affordance_weight={self.affordance_weight}, position_scale={self.position_scale}: need >= 0 and > 0"
            )
