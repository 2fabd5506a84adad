"""`BaselinePolicy`: what the learned image baselines share (LeRobot style), on top of `ActionChunkPolicy`.

RGB views, proprioception and the instruction through `RGBProcessor`; an observation history of `obs_horizon`
frames that `select_action` keeps itself; `forward(batch) -> (loss, logs)` over `compute_loss(b)`; a seeded noise
generator for the diffusion heads. A subclass defines `compute_loss(b)` and `sample_actions(b)` on the processed
batch; nothing else.
"""

from __future__ import annotations

import abc
import logging
from collections import deque
from typing import Any, ClassVar

import numpy as np
import torch

from trirelvla_agent.policies.common.chunking import ActionChunkPolicy
from trirelvla_agent.policies.common.configuration import BaselineConfig
from trirelvla_agent.policies.common.processor import RGBProcessor

logger = logging.getLogger(__name__)


class BaselinePolicy(ActionChunkPolicy):
    """Base of the learned image baselines: RGB preprocessing, observation history, action queue, checkpoints."""

    processor_class: ClassVar[type[RGBProcessor]] = RGBProcessor

    def __init__(self, config: BaselineConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self._history: deque[dict[str, Any]] = deque(maxlen=config.obs_horizon)
        self.register_buffer("trained_with_history", torch.tensor(True))
        """False once trained on windows without history (a dataset built without obs_horizon): `select_action`
        then repeats the current frame, as in training."""

    # ---- what a subclass defines ----
    @abc.abstractmethod
    def compute_loss(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        """Training loss on a processed batch and its parts (floats)."""

    # ---- training and inference ----
    def forward(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, float]]:
        b = self.prepare(batch)
        if self.training and "has_history" in b and bool(b["has_history"]) != bool(self.trained_with_history):
            if not bool(b["has_history"]):
                logger.warning(
                    "%s: training windows carry no observation history (obs_horizon=%d): the current frame is "
                    "repeated, in training and in select_action", self.name, self.config.obs_horizon,
                )  # fmt: skip
            self.trained_with_history.fill_(bool(b["has_history"]))
        loss, logs = self.compute_loss(b)
        logs["loss"] = float(loss.detach())
        return loss, logs

    def reset(self) -> None:
        """Start of an episode: drop queued actions and the observation history."""
        super().reset()
        self._history.clear()

    def _with_history(self, obs: dict[str, Any]) -> dict[str, Any]:
        """The last `obs_horizon` observations stacked (To, ...) per key, the first repeated at episode start."""
        keys = [k for k in self.processor.required_keys() if k != "instruction" and k in obs]
        self._history.append({k: np.asarray(obs[k]) for k in keys})
        frames = [self._history[0]] * (self.config.obs_horizon - len(self._history)) + list(self._history)
        return {**obs, **{k: np.stack([f[k] for f in frames]) for k in keys}}

    @torch.no_grad()
    def select_action(self, obs: dict[str, Any]) -> np.ndarray:
        """One env observation (no batch dim) -> one action (7,) float32; a new chunk every n_action_steps.
        With obs_horizon > 1 the policy keeps the last frames itself (every call's observation is recorded)."""
        if self.config.obs_horizon > 1 and bool(self.trained_with_history):
            obs = self._with_history(obs)
        return super().select_action(obs)

    def noise_generator(self, device: torch.device) -> torch.Generator:
        """A fresh generator seeded with `sample_seed`: inference noise is a function of the config only."""
        return torch.Generator(device=device).manual_seed(int(self.config.sample_seed))
