"""Configuration of the CogVLA baseline (Li et al., 2025, "CogVLA: Cognition-Aligned Vision-Language-Action
Model via Instruction-Driven Routing & Sparsification"; see `modeling_cogvla.py`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class CogVLAConfig(BaselineConfig):
    """CogVLA: FiLM-routed aggregation tokens, in-LLM pruning after `prune_layer`, parallel action slots."""

    agent_name: ClassVar[str] = "cogvla"
    description: ClassVar[str] = (
        "CogVLA (2025): instruction-FiLM aggregation tokens, visual token pruning inside the LLM, parallel action chunk"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {
        "tiny": {},
        "small": {"n_agg_tokens": 32, "prune_layer": 2},
    }
    int_fields: ClassVar[tuple[str, ...]] = ("n_agg_tokens", "prune_layer")

    n_agg_tokens: int = 16
    """Aggregation tokens that summarise the visual patches (EFA-Routing)."""
    prune_layer: int = 1
    """LLM layer after which visual tokens are pruned (LFP-Routing); must be below the layer count."""
    keep_ratio: float = 0.5
    """Fraction of the aggregation tokens kept after `prune_layer`."""
    lr: float = 3e-4
    """AdamW learning rate."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 < self.keep_ratio <= 1.0:
            raise ValueError(f"keep_ratio={self.keep_ratio}: must be in (0, 1]")
        n_layers = int(self.backbones["qwen3"]["num_hidden_layers"])
        if self.prune_layer >= n_layers:
            raise ValueError(f"prune_layer={self.prune_layer}: must be below the LLM's {n_layers} layers")
