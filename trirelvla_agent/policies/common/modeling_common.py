"""`BaselinePolicy`: the policy API every learned baseline shares with TriRelVLA (LeRobot style).

`reset()`, `select_action(obs)` with an action queue over the predicted chunk, `predict_action_chunk(batch)`,
`forward(batch) -> (loss, logs)` (what the generic trainer `trirelvla_agent.train.trainer` calls),
`save_pretrained(dir)` / `from_pretrained(dir)` in safetensors + JSON (never pickle), and the action / proprio
normalisation (q01/q99, mean/std) stored with the checkpoint. A subclass defines `compute_loss(b)` and
`sample_actions(b)` on the processed batch of `BaselineProcessor`; nothing else.
"""

from __future__ import annotations

import json
import logging
from collections import deque
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file
from torch import nn

from trirelvla_agent.backbones import build_tokenizer
from trirelvla_agent.policies.common.configuration_common import BaselineConfig
from trirelvla_agent.policies.common.processor_common import BaselineProcessor, Normalizer

logger = logging.getLogger(__name__)

WEIGHTS_FILE, CONFIG_FILE, STATS_FILE = "model.safetensors", "config.json", "normalization.json"


class BaselinePolicy(nn.Module):
    """Base of the learned image baselines: preprocessing, action queue, checkpoints."""

    config_class: ClassVar[type[BaselineConfig]] = BaselineConfig
    obs_mode: ClassVar[str] = "rgb"
    """What the policy needs from the env (csot-eval's `Agent.obs_mode`)."""
    privileged: ClassVar[bool] = False

    def __init__(self, config: BaselineConfig, tokenizer: Any = None) -> None:
        super().__init__()
        self.config = config
        self.normalizer = Normalizer(config.action_dim, config.proprio_dim)
        self._tokenizer = tokenizer
        self._processor: BaselineProcessor | None = None
        self._queue: deque[np.ndarray] = deque()
        self._history: deque[dict[str, Any]] = deque(maxlen=config.obs_horizon)
        self.register_buffer("trained_with_history", torch.tensor(True))
        """False once trained on windows without history (csot-train passes no obs_horizon to the dataset):
        `select_action` then repeats the current frame, as in training."""

    @property
    def name(self) -> str:
        return self.config.agent_name

    # ---- what a subclass defines ----
    def compute_loss(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        """Training loss on a processed batch and its parts (floats)."""
        raise NotImplementedError

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        """Normalised actions (B, chunk_size, action_dim) for a processed batch (inference)."""
        raise NotImplementedError

    # ---- preprocessing ----
    @property
    def processor(self) -> BaselineProcessor:
        if self._processor is None:
            tok = self._tokenizer or build_tokenizer(self.config.tokenizer_path, self.config.qwen3_path)
            self._processor = BaselineProcessor(self.config, tok)
        return self._processor

    def set_normalization(self, stats: dict) -> None:
        """Action/proprio statistics of the training data (the reader's `stats`)."""
        self.normalizer.set_stats(stats)

    def dataset_keys(self, available: tuple[str, ...] | list[str]) -> list[str]:
        """Observation keys to read from a dataset (RGB views and proprio; no depth, no masks)."""
        return [k for k in self.processor.required_keys() if k != "instruction"]

    def prepare(self, batch: dict[str, Any], batched: bool = True) -> dict[str, torch.Tensor]:
        return batch if "images" in batch else self.processor(batch, self.normalizer, batched=batched)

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

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Any], batched: bool = True) -> torch.Tensor:
        """Unnormalised actions (B, chunk_size, action_dim) in [-1, 1]."""
        pred = self.sample_actions(self.prepare(batch, batched))
        return self.normalizer.unnormalize_actions(pred.clamp(-1.0, 1.0))

    def reset(self) -> None:
        """Start of an episode: drop queued actions and the observation history."""
        self._queue.clear()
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
        if not self._queue:
            chunk = self.predict_action_chunk(obs, batched=False)[0, : self.config.n_action_steps]
            self._queue.extend(chunk.float().cpu().numpy())
        return self._queue.popleft().astype(np.float32)

    def noise_generator(self, device: torch.device) -> torch.Generator:
        """A fresh generator seeded with `sample_seed`: inference noise is a function of the config only."""
        return torch.Generator(device=device).manual_seed(int(self.config.sample_seed))

    # ---- checkpoints (safetensors + JSON only) ----
    def save_pretrained(self, directory: str | Path) -> Path:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        state = {k: v.detach().contiguous().cpu() for k, v in self.state_dict().items()}
        save_file(state, str(d / WEIGHTS_FILE), metadata={"format": "pt", "agent": self.name})
        (d / CONFIG_FILE).write_text(self.config.to_json())
        (d / STATS_FILE).write_text(json.dumps(self.normalizer.stats_dict(), indent=2))
        return d

    @classmethod
    def from_pretrained(cls, directory: str | Path, tokenizer: Any = None) -> BaselinePolicy:
        """Load a checkpoint written by `save_pretrained`; errors name the folder and what is wrong."""
        d = Path(directory)
        want = cls.config_class.agent_name
        try:
            saved = json.loads((d / CONFIG_FILE).read_text())
        except FileNotFoundError as exc:
            raise ValueError(f"{d} is not a {want} checkpoint: no {CONFIG_FILE}") from exc
        except json.JSONDecodeError as exc:
            raise ValueError(f"{d / CONFIG_FILE} is corrupt: {exc}") from exc
        if saved.get("type") != want:
            raise ValueError(f"{d} holds a {saved.get('type')!r} checkpoint, not {want!r}")
        try:
            state = load_file(str(d / WEIGHTS_FILE))
        except FileNotFoundError as exc:
            raise ValueError(f"{d} has no {WEIGHTS_FILE}") from exc
        except (SafetensorError, OSError, ValueError) as exc:
            raise ValueError(f"{d / WEIGHTS_FILE} is corrupt or not safetensors: {exc}") from exc
        policy = cls(cls.config_class.from_dict(saved), tokenizer=tokenizer)
        own = policy.state_dict()
        missing, unexpected = sorted(set(own) - set(state)), sorted(set(state) - set(own))
        shapes = sorted(k for k in set(own) & set(state) if own[k].shape != state[k].shape)
        if missing or unexpected or shapes:
            raise ValueError(
                f"checkpoint {d} does not match its configuration: missing {missing[:5]}, "
                f"unexpected {unexpected[:5]}, shape mismatch {shapes[:5]}"
            )
        policy.load_state_dict(state, strict=True)
        logger.info("loaded %s from %s", want, d)
        return policy.eval()
