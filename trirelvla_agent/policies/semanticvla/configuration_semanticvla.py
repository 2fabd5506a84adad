"""Configuration of the SemanticVLA baseline (Li et al., 2025, "SemanticVLA: Semantic-Aligned Sparsification and
Enhancement for Efficient Robotic Manipulation"; see `modeling_semanticvla.py`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class SemanticVLAConfig(BaselineConfig):
    """SemanticVLA: top-k instruction-relevant SigLIP tokens + geometric queries over DINOv2 tokens -> LLM."""

    agent_name: ClassVar[str] = "semanticvla"
    description: ClassVar[str] = (
        "SemanticVLA (2025): instruction-guided top-k visual token selection + geometric query tokens -> Qwen3"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {"tiny": {}, "small": {"top_k": 32, "n_geo_queries": 8}}
    int_fields: ClassVar[tuple[str, ...]] = ("top_k", "n_geo_queries", "action_head_dim")

    top_k: int = 16
    """Visual (SigLIP) tokens kept by the instruction-guided selection, over all views."""
    n_geo_queries: int = 4
    """Geometric query tokens that aggregate the DINOv2 tokens."""
    action_head_dim: int = 64
    """Width of the shared action-chunk head (TriRelVLA's)."""
    lr: float = 3e-4
    """AdamW learning rate."""
