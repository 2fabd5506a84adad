"""Running an expert for one episode and recording every step: what the demonstration generator calls.

`DemoCollector(env_id, env_kwargs).collect(task, seed)` resets a kept env to the episode drawn with `seed` for
`task`, runs that task's expert and returns a `Demo` with the observations each action saw, the actions, the
physics state before each action, rewards and dones. The expert's own randomization is seeded from the same seed,
so a (task, seed) pair always gives the same demonstration.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

import csot_bench  # noqa: F401  (registers the env ids)
from csot_bench.experts.scripted import EXPERTS


@dataclass
class Demo:
    """One recorded expert episode (arrays stacked over its T steps)."""

    success: bool
    obs: dict[str, np.ndarray]
    """Observation key -> (T, ...): obs[t] is what the action at t saw (the instruction is in `attrs`)."""
    actions: np.ndarray
    """(T, 7) float32."""
    states: np.ndarray
    """(T, S) float64: `env.get_state()` before action t (layout: `CSOTEnv.state_layout`)."""
    rewards: np.ndarray
    """(T,) float32."""
    dones: np.ndarray
    """(T,) bool: True at the last step of a successful episode."""
    attrs: dict = field(default_factory=dict)
    """instruction, task, episode_spec (JSON), seed, failure (None on success)."""


class DemoCollector:
    """Keeps one env and records expert episodes of any of its tasks."""

    def __init__(self, env_id: str, env_kwargs: dict):
        kwargs = {k: v for k, v in env_kwargs.items() if k != "task"}
        self.env_id, self.env_kwargs = env_id, kwargs
        self.env = gym.make(env_id, **kwargs).unwrapped
        self._task_envs: dict[str, gym.Env] = {}

    def _env_for(self, task: str):
        if task not in self._task_envs:
            if task not in self.env.tasks:
                raise ValueError(f"task {task!r} is not in {self.env_id} {self.env_kwargs}; valid: {list(self.env.tasks)}")
            self._task_envs[task] = gym.make(self.env_id, task=task, **self.env_kwargs).unwrapped
        return self._task_envs[task]

    def collect(self, task: str, seed: int) -> Demo:
        env = self._env_for(task)
        obs, info = env.reset(seed=seed)
        expert = EXPERTS[task](np.random.default_rng([seed, 1]))
        frames: dict[str, list] = {k: [] for k in obs if k != "instruction"}
        actions, states, rewards, dones = [], [], [], []
        success, failure = False, None
        for _ in range(env.episode.max_steps):
            for key in frames:
                frames[key].append(obs[key])
            states.append(env.get_state())
            action = expert.act(env.view, env.episode).astype(np.float32)
            actions.append(action)
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(reward)
            dones.append(bool(terminated))
            if info.get("physics_unstable"):
                failure = "physics unstable"
                break
            if terminated or truncated:
                success = bool(info["success"])
                break
        if not success and failure is None:
            failure = f"expert did not succeed within {env.episode.max_steps} steps (phase {expert.phase})"
        return Demo(
            success=success,
            obs={k: np.stack(v) for k, v in frames.items()},
            actions=np.stack(actions),
            states=np.stack(states),
            rewards=np.asarray(rewards, dtype=np.float32),
            dones=np.asarray(dones, dtype=bool),
            attrs={"instruction": env.episode.instruction, "task": task, "episode_spec": env.episode.to_json(),
                   "seed": int(seed), "failure": failure},
        )

    def close(self) -> None:
        for env in self._task_envs.values():
            env.close()
        self.env.close()
