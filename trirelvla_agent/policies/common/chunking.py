"""`ActionChunkPolicy`: an imitation policy that predicts chunks of actions from processed observations.

The observation goes through the policy's processor (`processor_class`, built on first use with the instruction
tokenizer) and its `Normalizer`; `sample_actions(b)` gives a chunk of normalised actions, `predict_action_chunk`
unnormalises them, and `select_action(obs)` executes `n_action_steps` actions of each chunk from a queue before
predicting the next. The normalisation statistics are buffers of the checkpoint and are also written as
`normalization.json`. TriRelVLA and the image baselines derive from it.
"""

from __future__ import annotations

import abc
import json
from collections import deque
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch

from trirelvla_agent.policies.common.backbones import build_tokenizer
from trirelvla_agent.policies.common.pretrained import PreTrainedPolicy
from trirelvla_agent.policies.common.processor import Normalizer, ObservationProcessor

STATS_FILE = "normalization.json"


class ActionChunkPolicy(PreTrainedPolicy):
    """Processor + normaliser + action queue. A subclass sets `processor_class` and defines `forward(batch)` and
    `sample_actions(b)`; its config has `action_dim`, `proprio_dim`, `n_action_steps`, `tokenizer_path`,
    `qwen3_path` and what its processor reads."""

    processor_class: ClassVar[type[ObservationProcessor]]

    def __init__(self, config: Any, tokenizer: Any = None) -> None:
        super().__init__(config)
        self.normalizer = Normalizer(config.action_dim, config.proprio_dim)
        self._tokenizer = tokenizer
        self._processor: ObservationProcessor | None = None
        self._queue: deque[np.ndarray] = deque()

    # ---- preprocessing ----
    @property
    def processor(self) -> ObservationProcessor:
        if self._processor is None:
            tok = self._tokenizer or build_tokenizer(self.config.tokenizer_path, self.config.qwen3_path)
            self._processor = self.processor_class(self.config, tok)
        return self._processor

    def set_normalization(self, stats: dict) -> None:
        """Action/proprio statistics of the training data (the reader's `stats`)."""
        self.normalizer.set_stats(stats)

    def dataset_keys(self, available: tuple[str, ...] | list[str]) -> list[str]:
        """Observation keys to read from a dataset: the processor's inputs."""
        return [k for k in self.processor.required_keys() if k != "instruction"]

    def prepare(self, batch: dict[str, Any], batched: bool = True) -> dict[str, torch.Tensor]:
        """The model batch of an observation dict (a batch already processed is returned as is)."""
        return batch if "images" in batch else self.processor(batch, self.normalizer, batched=batched)

    # ---- what a subclass defines ----
    @abc.abstractmethod
    def forward(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, float]]:
        """Training loss and its parts (floats, `loss` among them)."""

    @abc.abstractmethod
    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        """Normalised actions (B, chunk_size, action_dim) for a processed batch (inference)."""

    # ---- inference ----
    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Any], batched: bool = True) -> torch.Tensor:
        """Unnormalised actions (B, chunk_size, action_dim) in [-1, 1]."""
        pred = self.sample_actions(self.prepare(batch, batched))
        return self.normalizer.unnormalize_actions(pred.clamp(-1.0, 1.0))

    def reset(self) -> None:
        """Start of an episode: drop queued actions."""
        self._queue.clear()

    @torch.no_grad()
    def select_action(self, obs: dict[str, Any]) -> np.ndarray:
        """One env observation (no batch dim) -> one action (7,) float32; a new chunk every n_action_steps."""
        if not self._queue:
            chunk = self.predict_action_chunk(obs, batched=False)[0, : self.config.n_action_steps]
            self._queue.extend(chunk.float().cpu().numpy())
        return self._queue.popleft().astype(np.float32)

    # ---- checkpoints ----
    def save_extras(self, directory: Path) -> None:
        (directory / STATS_FILE).write_text(json.dumps(self.normalizer.stats_dict(), indent=2))
