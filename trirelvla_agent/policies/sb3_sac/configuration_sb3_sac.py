"""Configuration of the `sb3-sac` agent: SAC (Haarnoja et al., 2018, "Soft Actor-Critic: Off-Policy Maximum
Entropy Deep Reinforcement Learning with a Stochastic Actor") from stable-baselines3 on the privileged state."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from trirelvla_agent.policies.common.configuration import SB3Config


@dataclass
class SB3SACConfig(SB3Config):
    """SAC hyper-parameters (SB3 defaults unless noted)."""

    agent_name: ClassVar[str] = "sb3-sac"
    description: ClassVar[str] = "SAC (stable-baselines3) on the privileged state vector, one task (privileged)"

    buffer_size: int = 100_000
    """Replay buffer transitions."""
    learning_starts: int = 1_000
    """Random-action steps before the first update."""
    batch_size: int = 256
    """Minibatch of each gradient step."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if min(self.buffer_size, self.batch_size) < 1 or self.learning_starts < 0:
            raise ValueError(
                f"buffer_size={self.buffer_size}, batch_size={self.batch_size}, learning_starts="
                f"{self.learning_starts}: need >= 1, >= 1, >= 0"
            )
