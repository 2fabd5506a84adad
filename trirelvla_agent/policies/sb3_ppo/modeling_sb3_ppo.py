"""`sb3-ppo`: stable-baselines3's PPO (Schulman et al., 2017) on one CSOT-Bench task's privileged state.

Kept: SB3's PPO unchanged (clipped surrogate, GAE, Gaussian MLP policy). Changed: a distance-shaped reward by
default (`csot_bench.wrappers.DenseReward`, through `trirelvla_agent.rl.env`); the checkpoint is safetensors +
JSON instead of SB3's zip. Privileged: it reads object poses, never images.
"""

from __future__ import annotations

from typing import Any

from trirelvla_agent.policies.common.sb3 import SB3Policy
from trirelvla_agent.policies.sb3_ppo.configuration_sb3_ppo import SB3PPOConfig


class SB3PPOPolicy(SB3Policy):
    config_class = SB3PPOConfig

    @staticmethod
    def algorithm() -> type:
        from stable_baselines3 import PPO

        return PPO

    def algorithm_kwargs(self) -> dict[str, Any]:
        c = self.config
        return {"n_steps": c.n_steps, "batch_size": c.batch_size, "n_epochs": c.n_epochs}
