"""Configuration of the SpatialVLA baseline (Qu et al., 2025, "SpatialVLA: Exploring Spatial Representations for
Visual-Language-Action Model"; see `modeling_spatialvla.py`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class SpatialVLAConfig(BaselineConfig):
    """SpatialVLA: SigLIP patches + Ego3D position encoding, action tokens on adaptive (data-fitted) grids."""

    agent_name: ClassVar[str] = "spatialvla"
    description: ClassVar[str] = (
        "SpatialVLA (Qu et al. 2025): Ego3D position encoding from depth, adaptive action grids, action-token CE"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {"tiny": {}, "small": {"n_bins": 64, "pe_freqs": 8}}
    int_fields: ClassVar[tuple[str, ...]] = ("n_bins", "pe_freqs")

    chunk_size: int = 4
    """Actions predicted per forward (SpatialVLA: 4)."""
    n_action_steps: int = 4
    """Actions executed per prediction."""
    n_bins: int = 32
    """Grid cells per action dimension."""
    pe_freqs: int = 6
    """Sinusoidal frequencies per coordinate of the Ego3D position encoding."""
    max_depth: float = 5.0
    """Depth (m) above which a pixel counts as invalid (sky, far background): clipped to this value."""
    lr: float = 3e-4
    """AdamW learning rate."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.n_bins < 2:
            raise ValueError(f"n_bins={self.n_bins}: must be >= 2")
        if self.max_depth <= 0:
            raise ValueError(f"max_depth={self.max_depth}: must be > 0")
