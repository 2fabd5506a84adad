"""`SB3Policy`: stable-baselines3 agents (Haarnoja et al. 2018 SAC; Schulman et al. 2017 PPO) on the privileged
`state` observation of one task, behind the same `PreTrainedPolicy` interface as the imitation agents.

They learn online (`learns_online`): `learn()` runs SB3's own loop (`model.learn`) on the task's env, not the
generic imitation trainer. Checkpoints are safetensors of the SB3 policy network's state dict plus `config.json`
(no pickled zip); loading rebuilds the network from the config and the state-mode spaces, with no env.
`privileged = True`: results of these agents are marked privileged wherever they appear.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch

from trirelvla_agent.policies.common.configuration import SB3Config
from trirelvla_agent.policies.common.pretrained import PreTrainedPolicy
from trirelvla_agent.rl.env import make_state_env, state_spaces


class SB3Policy(PreTrainedPolicy):
    """An SB3 algorithm (`algorithm`, e.g. `stable_baselines3.SAC`); `self.policy` is its policy network."""

    obs_mode: ClassVar[str] = "state"
    privileged: ClassVar[bool] = True
    learns_online: ClassVar[bool] = True

    def __init__(self, config: SB3Config) -> None:
        super().__init__(config)
        self.model = None  # the SB3 algorithm, while training
        obs_space, act_space = state_spaces()
        alg = self.algorithm()
        policy_cls = alg.policy_aliases["MlpPolicy"]
        self.policy = policy_cls(obs_space, act_space, lambda _: config.learning_rate, **self.policy_kwargs())
        self.policy.set_training_mode(False)

    # ---- what a subclass defines ----
    @staticmethod
    def algorithm() -> type:
        raise NotImplementedError

    def algorithm_kwargs(self) -> dict[str, Any]:
        return {}

    def policy_kwargs(self) -> dict[str, Any]:
        return {"net_arch": list(self.config.net_arch)}

    # ---- training ----
    def make_env(self):
        env = make_state_env(self.config.task, self.config.suite, "train", reward=self.config.reward)
        env.reset(seed=self.config.seed)
        return env

    def learn(self, total_timesteps: int | None = None) -> SB3Policy:
        """SB3's training loop on the task's env; the trained network replaces `self.policy`."""
        cfg = self.config
        self.model = self.algorithm()(
            "MlpPolicy", self.make_env(), learning_rate=cfg.learning_rate, seed=cfg.seed, device="cpu", verbose=0,
            policy_kwargs=self.policy_kwargs(), **self.algorithm_kwargs(),
        )  # fmt: skip
        self.model.learn(total_timesteps=total_timesteps or cfg.total_timesteps)
        self.policy = self.model.policy
        self.policy.set_training_mode(False)
        return self

    # ---- acting ----
    def reset(self) -> None:
        """Stateless MLP policies: nothing to forget."""

    @torch.no_grad()
    def select_action(self, obs: np.ndarray) -> np.ndarray:
        """State vector (43,) -> deterministic action (7,) float32 in [-1, 1]."""
        action, _ = self.policy.predict(np.asarray(obs, dtype=np.float32), deterministic=True)
        return np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)

    # ---- checkpoints: the SB3 policy network's tensors ----
    def weights_state_dict(self) -> dict[str, torch.Tensor]:
        return self.policy.state_dict()

    def load_weights_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        self.policy.load_state_dict(state, strict=True)
