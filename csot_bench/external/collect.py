"""Demo collection for the external suites, with the `DemoCollector(env_id, env_kwargs).collect(task, seed)`
interface of `csot_bench.experts.collect` (what `csot-generate --collector` loads), returning the same `Demo`.

Actions are the native 4-D ones (Demo.actions is (T, 4) here). `expert_success` runs the experts in state mode
(no rendering) over fixed seeds: what the tests and the README figures use.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import csot_bench  # noqa: F401  (registers the env ids)
from csot_bench.experts.collect import Demo
from csot_bench.external.experts import make_expert


class ExternalDemoCollector:
    """Keeps one env per task of an external suite and records expert episodes."""

    def __init__(self, env_id: str, env_kwargs: dict):
        self.env_id = env_id
        self.env_kwargs = {k: v for k, v in env_kwargs.items() if k != "task"}
        self._envs: dict[str, gym.Env] = {}

    def _env_for(self, task: str):
        if task not in self._envs:
            self._envs[task] = gym.make(self.env_id, task=task, **self.env_kwargs).unwrapped
        return self._envs[task]

    def collect(self, task: str, seed: int) -> Demo:
        env = self._env_for(task)
        obs, info = env.reset(seed=seed)
        expert = make_expert(env.SUITE, task, np.random.default_rng([seed, 1]))
        frames: dict[str, list] = {k: [] for k in obs if k != "instruction"} if isinstance(obs, dict) else {"state": []}
        actions, states, rewards, dones = [], [], [], []
        success = False
        for _ in range(env.episode.max_steps):
            for key in frames:
                frames[key].append(obs[key] if isinstance(obs, dict) else obs)
            states.append(env.get_state())
            action = expert.act(env)
            actions.append(action)
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(reward)
            dones.append(bool(terminated))
            if terminated or truncated:
                success = bool(info["success"])
                break
        failure = None if success else f"expert did not succeed within {env.episode.max_steps} steps (phase {expert.phase})"
        return Demo(
            success=success,
            obs={k: np.stack(v) for k, v in frames.items()},
            actions=np.stack(actions).astype(np.float32),
            states=np.stack(states),
            rewards=np.asarray(rewards, dtype=np.float32),
            dones=np.asarray(dones, dtype=bool),
            attrs={"instruction": env.episode.instruction, "task": task, "episode_spec": env.episode.to_json(),
                   "seed": int(seed), "failure": failure},
        )

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()


def expert_success(env_id: str, task: str, split: str, level: int, seeds) -> tuple[float, list[bool]]:
    """Success rate of the task's expert over `seeds` (state mode, no rendering)."""
    env = gym.make(env_id, task=task, split=split, level=level, obs_mode="state").unwrapped
    results = []
    for seed in seeds:
        env.reset(seed=int(seed))
        expert = make_expert(env.SUITE, task)
        info = {"success": False}
        for _ in range(env.episode.max_steps):
            _, _, terminated, truncated, info = env.step(expert.act(env))
            if terminated or truncated:
                break
        results.append(bool(info["success"]))
    env.close()
    return float(np.mean(results)), results
