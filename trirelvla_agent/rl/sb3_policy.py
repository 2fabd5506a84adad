"""`SB3Config` / `SB3Policy`: stable-baselines3 agents (Haarnoja et al. 2018 SAC; Schulman et al. 2017 PPO) on
the privileged `state` observation of one task, behind the same policy API as the learned image agents.

Training runs SB3's own loop (`model.learn`), not the generic imitation trainer: these agents learn from reward,
not demonstrations. Checkpoints are safetensors of the SB3 policy's state dict plus `config.json` (no pickled
zip); loading rebuilds the SB3 policy network from the config and the state-mode spaces, with no env.
`privileged = True`: results of these agents are marked privileged wherever they appear.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
from safetensors.torch import load_file, save_file

from trirelvla_agent.rl.env import make_state_env, state_spaces

logger = logging.getLogger(__name__)
WEIGHTS_FILE, CONFIG_FILE = "model.safetensors", "config.json"


@dataclass
class SB3Config:
    """Settings shared by the SB3 agents."""

    agent_name: ClassVar[str] = "sb3"

    task: str = "lift"
    """The one task trained on (a name of `csot_bench.tasks.TASKS`)."""
    suite: str = "task"
    """Suite whose train split supplies the episodes."""
    reward: str = "dense"
    """"dense" (distance-shaped, see `trirelvla_agent.rl.env`) or "sparse" (the benchmark's success reward)."""
    total_timesteps: int = 20_000
    """Environment steps of `learn`."""
    learning_rate: float = 3e-4
    """Adam learning rate."""
    net_arch: tuple[int, ...] = (256, 256)
    """Hidden layers of the actor and critic MLPs."""
    seed: int = 0
    """Seed of SB3 and the env."""
    preset: str = "tiny"
    """Accepted for `csot-train --preset`; the SB3 agents have one size."""

    def __post_init__(self) -> None:
        from csot_bench.tasks import TASKS

        self.net_arch = tuple(int(x) for x in self.net_arch)
        if self.task not in TASKS:
            raise ValueError(f"task={self.task!r}: expected one of {sorted(TASKS)}")
        if self.reward not in ("dense", "sparse"):
            raise ValueError(f"reward={self.reward!r}: expected 'dense' or 'sparse'")
        if self.total_timesteps < 1 or self.learning_rate <= 0 or not self.net_arch:
            raise ValueError(
                f"total_timesteps={self.total_timesteps}, learning_rate={self.learning_rate}, "
                f"net_arch={self.net_arch}: need >= 1, > 0 and at least one layer"
            )

    @classmethod
    def from_preset(cls, preset: str = "tiny", **overrides: Any) -> SB3Config:
        return cls(preset=preset, **overrides)

    def to_json(self) -> str:
        return json.dumps({"type": self.agent_name, **asdict(self)}, indent=2, sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SB3Config:
        data = {k: v for k, v in data.items() if k != "type"}
        unknown = sorted(set(data) - {f.name for f in dataclasses.fields(cls)})
        if unknown:
            raise ValueError(f"unknown {cls.__name__} fields {unknown}")
        return cls(**data)

    @classmethod
    def train(cls, config: SB3Config, output_dir: str | Path) -> Path:
        """What a train CLI calls for a policy that is not an imitation model: SB3's loop, then a checkpoint
        in `<output_dir>/train/final`."""
        from trirelvla_agent.registry import get_agent

        policy = get_agent(cls.agent_name).policy_cls(config)
        policy.learn()
        return policy.save_pretrained(Path(output_dir) / "train" / "final")


class SB3Policy:
    """An SB3 algorithm (`algorithm`, e.g. `stable_baselines3.SAC`) behind `reset` / `select_action` /
    `save_pretrained` / `from_pretrained`."""

    config_class: ClassVar[type[SB3Config]] = SB3Config
    obs_mode: ClassVar[str] = "state"
    privileged: ClassVar[bool] = True

    def __init__(self, config: SB3Config) -> None:
        self.config = config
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

    def set_normalization(self, stats: dict) -> None:
        """Called by `csot-train` on imitation policies; an RL agent stops it there with the command to use."""
        raise SystemExit(
            f"{self.config.agent_name} learns from reward, not demonstrations: run "
            f"python -m trirelvla_agent.rl.train --agent {self.config.agent_name} --task {self.config.task} ..."
        )

    # ---- acting ----
    def reset(self) -> None:
        """Stateless MLP policies: nothing to forget."""

    def eval(self) -> SB3Policy:
        self.policy.set_training_mode(False)
        return self

    @torch.no_grad()
    def select_action(self, obs: np.ndarray) -> np.ndarray:
        """State vector (43,) -> deterministic action (7,) float32 in [-1, 1]."""
        action, _ = self.policy.predict(np.asarray(obs, dtype=np.float32), deterministic=True)
        return np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)

    def parameters(self):
        return self.policy.parameters()

    # ---- checkpoints ----
    def save_pretrained(self, directory: str | Path) -> Path:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        state = {k: v.detach().contiguous().cpu() for k, v in self.policy.state_dict().items()}
        save_file(state, str(d / WEIGHTS_FILE), metadata={"format": "pt", "agent": self.config.agent_name})
        (d / CONFIG_FILE).write_text(self.config.to_json())
        return d

    @classmethod
    def from_pretrained(cls, directory: str | Path) -> SB3Policy:
        d = Path(directory)
        want = cls.config_class.agent_name
        try:
            saved = json.loads((d / CONFIG_FILE).read_text())
            state = load_file(str(d / WEIGHTS_FILE))
        except (FileNotFoundError, json.JSONDecodeError) as exc:
            raise ValueError(f"{d} is not a readable {want} checkpoint: {exc}") from exc
        if saved.get("type") != want:
            raise ValueError(f"{d} holds a {saved.get('type')!r} checkpoint, not {want!r}")
        policy = cls(cls.config_class.from_dict(saved))
        policy.policy.load_state_dict(state, strict=True)
        logger.info("loaded %s from %s", want, d)
        return policy.eval()
