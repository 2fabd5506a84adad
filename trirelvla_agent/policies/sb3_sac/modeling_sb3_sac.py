"""`sb3-sac`: stable-baselines3's SAC (Haarnoja et al., 2018) on one CSOT-Bench task's privileged state.

Kept: SB3's SAC unchanged (twin Q critics, target networks, automatic entropy tuning, tanh-squashed Gaussian
actor). Changed: a distance-shaped reward by default (`csot_bench.wrappers.DenseReward`, through
`trirelvla_agent.rl.env`); the checkpoint is safetensors + JSON instead of SB3's zip. Privileged: it reads object
poses, never images.
"""

from __future__ import annotations

from typing import Any

from trirelvla_agent.policies.common.sb3 import SB3Policy
from trirelvla_agent.policies.sb3_sac.configuration_sb3_sac import SB3SACConfig


class SB3SACPolicy(SB3Policy):
    config_class = SB3SACConfig

    @staticmethod
    def algorithm() -> type:
        from stable_baselines3 import SAC

        return SAC

    def algorithm_kwargs(self) -> dict[str, Any]:
        c = self.config
        return {"buffer_size": c.buffer_size, "learning_starts": c.learning_starts, "batch_size": c.batch_size}
