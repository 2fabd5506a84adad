"""`PreTrainedPolicy`: the one base of every agent's policy, with the interface that csot-train, the trainer and
the csot-eval adapter call (LeRobot style).

- What the policy is (class attributes): `config_class` (its `PolicyConfig`), `obs_mode` ("rgb", "rgbd" or
  "state": what csot-eval renders for it), `privileged`, `learns_online`, `stages`.
- Acting: `reset()` at the start of an episode, `select_action(obs)` once per step.
- Learning from demonstrations (`learns_online` False; `trirelvla_agent.train`): `forward(batch) -> (loss, logs)`,
  `set_normalization(stats)`, `dataset_keys(available)`, `set_stage(stage)` for each of `stages` (default: one
  stage, `None`), `after_optimizer_step()`.
- Learning online from reward (`learns_online` True; `trirelvla_agent.train.online`): `learn()`.
- Checkpoints, one implementation for all: `save_pretrained(dir)` writes `model.safetensors` (the tensors of
  `weights_state_dict()`) and `config.json`, then what `save_extras(dir)` adds; `from_pretrained(dir)` rebuilds the
  policy from that `config.json` and loads the weights; `load_weights(dir)` loads them into a policy already
  built. Local folders only (nothing is downloaded), safetensors only (never pickle), and every mismatch between
  the weights and the configuration is a ValueError naming the folder.
"""

from __future__ import annotations

import abc
import json
import logging
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file
from torch import nn

from trirelvla_agent.policies.common.configuration import PolicyConfig

logger = logging.getLogger(__name__)

WEIGHTS_FILE, CONFIG_FILE = "model.safetensors", "config.json"
WEIGHTS_METADATA = {"format": "pt"}
"""The safetensors header's metadata: a single entry, because the library writes several in a random order, and
the bytes of a weights file (their sha256 names the weights of a leaderboard row) must not depend on the run that
wrote them. The agent is named by config.json's `architecture`."""

P = TypeVar("P", bound="PreTrainedPolicy")


def read_weights(directory: Path) -> dict[str, torch.Tensor]:
    """The tensors of `directory/model.safetensors`; a ValueError if it is missing, corrupt or not safetensors."""
    try:
        return load_file(str(directory / WEIGHTS_FILE))
    except FileNotFoundError as exc:
        raise ValueError(f"{directory} has no {WEIGHTS_FILE}") from exc
    except (SafetensorError, OSError, ValueError) as exc:
        raise ValueError(f"{directory / WEIGHTS_FILE} is corrupt or not safetensors: {exc}") from exc
    except BaseException as exc:  # the Rust reader's panic on some malformed files is a BaseException
        if type(exc).__name__ != "PanicException":
            raise
        raise ValueError(f"{directory / WEIGHTS_FILE} is corrupt or not safetensors: {exc}") from None


class PreTrainedPolicy(nn.Module, abc.ABC):
    """Base of every agent's policy; `XPolicy` in `modeling_<folder>.py`, configured by `XConfig`."""

    config_class: ClassVar[type[PolicyConfig]]
    """The policy's configuration class."""
    obs_mode: ClassVar[str] = "rgb"
    """What the policy needs from the env (csot-eval's `Agent.obs_mode`): "rgb", "rgbd" or "state"."""
    privileged: ClassVar[bool] = False
    """True if the policy reads simulator state (its results are marked privileged)."""
    learns_online: ClassVar[bool] = False
    """False: trained on demonstrations (`forward`); True: learns from reward in the env (`learn`)."""
    stages: ClassVar[tuple[int | None, ...]] = (None,)
    """Training stages in order (`csot-train --stage all`); (None,): a single stage, saved under `train/`."""

    def __init__(self, config: PolicyConfig) -> None:
        super().__init__()
        self.config = config

    @property
    def name(self) -> str:
        """The agent's name (`config_class.agent_name`)."""
        return self.config_class.agent_name

    # ---- acting ----
    @abc.abstractmethod
    def reset(self) -> None:
        """Start of an episode: forget queued actions and observations."""

    @abc.abstractmethod
    def select_action(self, obs: Any) -> np.ndarray:
        """One env observation (no batch dim) -> one action, float32 in [-1, 1]."""

    # ---- learning from demonstrations (learns_online False) ----
    def forward(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, float]]:
        """Training loss of a batch of demonstration windows, and its parts as floats (`loss` among them)."""
        raise NotImplementedError(self._not_this_kind())

    def set_normalization(self, stats: dict) -> None:
        """Action / proprio statistics of the training data (the dataset reader's `stats`)."""
        raise NotImplementedError(self._not_this_kind())

    def dataset_keys(self, available: tuple[str, ...] | list[str]) -> list[str]:
        """Observation keys to read from a dataset whose files have the keys `available`."""
        raise NotImplementedError(self._not_this_kind())

    def set_stage(self, stage: int | None) -> list[str]:
        """Prepare training stage `stage` (one of `stages`: what is frozen, what trains); returns what trains."""
        if stage not in self.stages:
            raise ValueError(f"stage={stage!r}: {self.name} trains in stages {list(self.stages)}")
        return [n for n, _ in self.named_children()]

    def after_optimizer_step(self) -> None:
        """Called by the trainer after each optimizer step."""

    def training_dataset(self, dataset: Any) -> Any:
        """The dataset the trainer draws from, given the demo windows (a policy may add training-only targets
        derived from privileged demo data; evaluation never sees them). Default: the windows as they are."""
        return dataset

    # ---- learning online (learns_online True) ----
    def learn(self: P) -> P:
        """Train in the environment, from reward."""
        raise NotImplementedError(self._not_this_kind())

    def _not_this_kind(self) -> str:
        if self.learns_online:
            return f"{self.name} learns online from reward (csot-train --agent {self.name} --task TASK)"
        return f"{self.name} learns from demonstrations (csot-train --agent {self.name} --data FILE ...)"

    # ---- checkpoints ----
    def weights_state_dict(self) -> dict[str, torch.Tensor]:
        """The tensors a checkpoint holds (the module's state dict)."""
        return self.state_dict()

    def load_weights_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        """Load what `weights_state_dict` gave (names and shapes already checked)."""
        self.load_state_dict(state, strict=True)

    def save_extras(self, directory: Path) -> None:
        """Further files of a checkpoint, written after the weights and config.json."""

    def save_pretrained(self, directory: str | Path) -> Path:
        """Write the checkpoint folder `directory` (created if needed); returns it."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        state = {k: v.detach().contiguous().cpu() for k, v in self.weights_state_dict().items()}
        save_file(state, str(d / WEIGHTS_FILE), metadata=WEIGHTS_METADATA)
        (d / CONFIG_FILE).write_text(self.config.to_json())
        self.save_extras(d)
        return d

    @classmethod
    def read_config(cls, directory: str | Path) -> PolicyConfig:
        """The configuration saved in checkpoint folder `directory`, which must be one of this agent."""
        d = Path(directory)
        try:
            saved = json.loads((d / CONFIG_FILE).read_text())
        except FileNotFoundError as exc:
            title = cls.__name__.removesuffix("Policy")
            raise ValueError(f"{d} is not a {title} checkpoint: no {CONFIG_FILE}") from exc
        except json.JSONDecodeError as exc:
            raise ValueError(f"{d / CONFIG_FILE} is corrupt: {exc}") from exc
        want = cls.config_class.agent_name
        if saved.get("type") != want:
            raise ValueError(f"{d} holds a {saved.get('type')!r} checkpoint, not {want!r}")
        return cls.config_class.from_dict(saved)

    @classmethod
    def from_pretrained(cls: type[P], directory: str | Path, config: PolicyConfig | None = None, **kwargs: Any) -> P:
        """Load a checkpoint written by `save_pretrained`, in eval mode. `config`, if given, must equal the saved
        one (a ValueError lists the fields that differ); `kwargs` go to the constructor (e.g. `tokenizer`)."""
        d = Path(directory)
        saved = cls.read_config(d)
        if config is not None:
            a, b = config.to_dict(), saved.to_dict()
            diff = sorted(k for k in a if k not in cls.config_class.state_fields and a[k] != b.get(k))
            if diff:
                raise ValueError(f"checkpoint {d} has another configuration: fields {diff} differ")
        state = read_weights(d)
        policy = cls(saved, **kwargs)
        policy._load_checked(state, d)
        logger.info("loaded %s from %s", policy.name, d)
        return policy.eval()

    def load_weights(self, directory: str | Path) -> None:
        """Load the weights of checkpoint folder `directory` into this policy as it is built (strict)."""
        d = Path(directory)
        self._load_checked(read_weights(d), d)

    def _load_checked(self, state: dict[str, torch.Tensor], source: Path) -> None:
        own = self.weights_state_dict()
        missing, unexpected = sorted(set(own) - set(state)), sorted(set(state) - set(own))
        shapes = sorted(k for k in set(own) & set(state) if own[k].shape != state[k].shape)
        if missing or unexpected or shapes:
            raise ValueError(
                f"checkpoint {source} does not match its configuration: missing {missing[:5]}, "
                f"unexpected {unexpected[:5]}, shape mismatch {shapes[:5]}"
            )
        self.load_weights_state_dict(state)
