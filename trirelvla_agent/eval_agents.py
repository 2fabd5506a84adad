"""Every learned agent of the registry as a `csot_bench.agents.Agent`, for `csot-eval --agent NAME`.

Each factory (`trirelvla`, `openvla`, `openvla_oft`, `diffusion_policy`, `octo`, `semanticvla`, `cogvla`,
`sb3_sac`, `sb3_ppo`) is an entry point of the group `csot_bench.agents`:

    [project.entry-points."csot_bench.agents"]
    trirelvla = "trirelvla_agent.eval_agents:trirelvla"
    openvla-oft = "trirelvla_agent.eval_agents:openvla_oft"
    ...

`factory(checkpoint, **kwargs)` loads the policy with its class's `from_pretrained` (the class found through
the registry), and the agent's `reset()` clears the policy's action queue, `act(obs)` calls
`select_action(obs)` and returns a (7,) float32 array clipped to [-1, 1]. `obs_mode` comes from the policy
class (`"rgb"` for the image baselines, `"state"` for the SB3 agents), else from what its processor needs
(`"rgbd"` when it reads depth: TriRelVLA); `privileged` likewise (True for the SB3 agents).
`checkpoint` may be a checkpoint folder (with `config.json`) or a `csot-train` output folder, whose last
stage's `final/` is used.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from csot_bench.agents.base import Agent
from csot_bench.agents.registry import MissingCheckpointError
from trirelvla_agent.registry import get_agent


def resolve_checkpoint(checkpoint: str | Path) -> Path:
    """A folder with `config.json`, or the `final/` of the last stage of a csot-train output folder."""
    p = Path(checkpoint)
    if (p / "config.json").is_file():
        return p
    finals = sorted(p.glob("*/final/config.json"))
    if not finals:
        raise MissingCheckpointError(f"{p} is neither a checkpoint (no config.json) nor a csot-train output folder")
    return finals[-1].parent


def _obs_mode(policy: Any) -> str:
    mode = getattr(type(policy), "obs_mode", None)
    if mode is not None:
        return mode
    needs = policy.processor.required_keys()
    return "rgbd" if any(k.endswith("_depth") for k in needs) else "rgb"


class LearnedAgent(Agent):
    """A policy with `reset()` / `select_action(obs)` behind the harness's `Agent` contract."""

    requires_checkpoint = True

    def __init__(self, name: str, policy: Any, checkpoint: str, seed: int = 0) -> None:
        super().__init__(seed)
        self.name, self.policy, self.checkpoint = name, policy, checkpoint
        self.version = Path(checkpoint).resolve().name
        self.obs_mode = _obs_mode(policy)
        self.privileged = bool(getattr(type(policy), "privileged", False))

    def reset(self) -> None:
        self.policy.reset()

    def act(self, obs: Any) -> np.ndarray:
        action = np.asarray(self.policy.select_action(obs), dtype=np.float32).reshape(-1)
        if action.shape != (7,):
            raise ValueError(f"{self.name}: policy returned an action of shape {action.shape}, expected (7,)")
        return np.clip(action, -1.0, 1.0)


def load_agent(name: str, checkpoint: str | None, seed: int = 0, device: str = "cpu", **kwargs: Any) -> LearnedAgent:
    """The registered agent `name` loaded from `checkpoint` (a MissingCheckpointError without one)."""
    if kwargs:
        raise ValueError(f"agent {name!r} takes only seed and device, got {sorted(kwargs)}")
    if checkpoint is None:
        raise MissingCheckpointError(
            f"agent {name!r} needs weights: pass --checkpoint DIR (train one with csot-train --agent {name})"
        )
    path = resolve_checkpoint(checkpoint)
    policy = get_agent(name).policy_cls.from_pretrained(path).eval()
    if hasattr(policy, "to"):
        policy.to(device)
    return LearnedAgent(name, policy, str(path), seed)


def _factory(name: str):
    def factory(checkpoint: str | None = None, **kwargs: Any) -> LearnedAgent:
        return load_agent(name, checkpoint, **kwargs)

    factory.__name__ = factory.__qualname__ = name.replace("-", "_")
    factory.__doc__ = f"csot-eval factory of the registered agent {name!r} (needs --checkpoint)."
    factory.requires_checkpoint = True
    return factory


trirelvla = _factory("trirelvla")
openvla = _factory("openvla")
openvla_oft = _factory("openvla-oft")
diffusion_policy = _factory("diffusion-policy")
octo = _factory("octo")
semanticvla = _factory("semanticvla")
cogvla = _factory("cogvla")
sb3_sac = _factory("sb3-sac")
sb3_ppo = _factory("sb3-ppo")

FACTORIES = {
    "trirelvla": trirelvla, "openvla": openvla, "openvla-oft": openvla_oft, "diffusion-policy": diffusion_policy,
    "octo": octo, "semanticvla": semanticvla, "cogvla": cogvla, "sb3-sac": sb3_sac, "sb3-ppo": sb3_ppo,
}  # fmt: skip
"""Entry-point name -> factory (the names `csot-eval --agent` takes; pyproject lists the same)."""
