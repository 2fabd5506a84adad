"""Configuration of the CogACT baseline (Li et al., 2024, "CogACT: A Foundational Vision-Language-Action Model
for Synergizing Cognition and Action in Robotic Manipulation"; see `modeling_cogact.py`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from trirelvla_agent.policies.common.configuration import BaselineConfig


@dataclass
class CogACTConfig(BaselineConfig):
    """CogACT: cognition token of the VLM -> DiT action module (adaLN), CFG, adaptive action ensembling."""

    agent_name: ClassVar[str] = "cogact"
    description: ClassVar[str] = (
        "CogACT (Li et al. 2024): VLM cognition token conditions a DiT action diffusion head, CFG, adaptive ensembling"
    )
    preset_overrides: ClassVar[dict[str, dict[str, Any]]] = {
        "tiny": {},
        "small": {"dit_dim": 128, "dit_layers": 4, "dit_heads": 4},
    }
    int_fields: ClassVar[tuple[str, ...]] = (
        "dit_dim", "dit_layers", "dit_heads", "num_train_timesteps", "num_inference_steps", "repeated_diffusion_steps",
    )  # fmt: skip

    chunk_size: int = 8
    """Actions denoised together: the current one and the next chunk_size - 1 (CogACT: 16)."""
    n_action_steps: int = 1
    """Steps between predictions; with `adaptive_ensemble` every step's action combines all chunks covering it."""
    dit_dim: int = 64
    """Width of the diffusion transformer (CogACT-Base: 768)."""
    dit_layers: int = 2
    """DiT blocks (CogACT-Base: 12)."""
    dit_heads: int = 2
    """Attention heads of the DiT."""
    num_train_timesteps: int = 100
    """DDPM training steps (squared-cosine schedule)."""
    num_inference_steps: int = 10
    """DDIM steps at inference (CogACT: 10)."""
    repeated_diffusion_steps: int = 4
    """Noise draws per training sample (CogACT repeats the diffusion loss over several steps per VLM pass)."""
    cond_drop_prob: float = 0.1
    """Probability of replacing the cognition feature by the learned null condition in training (for CFG)."""
    cfg_scale: float = 1.5
    """Classifier-free guidance scale at inference (1: conditional prediction only; CogACT: 1.5)."""
    adaptive_ensemble: bool = True
    """Combine the actions predicted for the current step by earlier chunks (weights from cosine similarity)."""
    ensemble_alpha: float = 0.1
    """Sharpness of the ensemble weights exp(alpha * cos(a_i, a_newest)) (CogACT: 0.1)."""
    lr: float = 3e-4
    """AdamW learning rate."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.dit_dim % self.dit_heads:
            raise ValueError(f"dit_dim={self.dit_dim} is not divisible by dit_heads={self.dit_heads}")
        if self.num_train_timesteps % self.num_inference_steps:
            raise ValueError(
                f"num_inference_steps={self.num_inference_steps} must divide num_train_timesteps="
                f"{self.num_train_timesteps}"
            )
        if not 0.0 <= self.cond_drop_prob < 1.0:
            raise ValueError(f"cond_drop_prob={self.cond_drop_prob}: must be in [0, 1)")
        if self.cfg_scale < 0.0:
            raise ValueError(f"cfg_scale={self.cfg_scale}: must be >= 0")
        if self.ensemble_alpha < 0.0:
            raise ValueError(f"ensemble_alpha={self.ensemble_alpha}: must be >= 0")
