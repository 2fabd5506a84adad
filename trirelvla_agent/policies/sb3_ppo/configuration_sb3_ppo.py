"""Configuration of the `sb3-ppo` agent: PPO (Schulman et al., 2017, "Proximal Policy Optimization Algorithms")
from stable-baselines3 on the privileged state."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from trirelvla_agent.policies.common.configuration import SB3Config


@dataclass
class SB3PPOConfig(SB3Config):
    """PPO hyper-parameters (SB3 defaults unless noted)."""

    agent_name: ClassVar[str] = "sb3-ppo"
    description: ClassVar[str] = "PPO (stable-baselines3) on the privileged state vector, one task (privileged)"

    n_steps: int = 1024
    """Rollout steps per update."""
    batch_size: int = 64
    """Minibatch of each gradient step."""
    n_epochs: int = 10
    """Epochs over each rollout."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layers of the policy and value MLPs (SB3's default)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if min(self.n_steps, self.batch_size, self.n_epochs) < 1:
            raise ValueError(
                f"n_steps={self.n_steps}, batch_size={self.batch_size}, n_epochs={self.n_epochs}: each must be >= 1"
            )
