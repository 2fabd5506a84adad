"""Stand-ins for `csot_bench.experts.collect.DemoCollector` in the dataset tests and dry runs.

A collector is loaded by `module:Class` (`csot-generate --collector tests.data.fakes:FakeCollector`), in worker
processes too: run from the repository root, or with it on PYTHONPATH.

`FakeCollector` has the collector interface and produces small, seed-determined episodes with the dtypes,
shapes and mask labels of the real observation contract. Its "simulator" is `FakeEnv`, whose state evolves
as `state[t + 1] = state[t] + 0.1 * pad(action[t])`, so `csot-replay`'s logic can be exercised on its demos.

Environment variables (so a subprocess can be tuned): `CSOT_FAKE_DELAY` (seconds slept per episode) and
`CSOT_FAKE_FAIL_EVERY` (attempts whose seed is a multiple of it fail; default 4).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time

import numpy as np

from csot_bench.labels import ACTION_DIM, MASK_LABELS, PROPRIO_DIM

STATE_DIM = 12
"""Length of the fake simulator state."""


@dataclasses.dataclass
class Demo:
    """One collected episode (the same fields as `csot_bench.experts.collect.Demo`)."""

    success: bool
    """Whether the expert succeeded."""
    obs: dict[str, np.ndarray]
    """Observation key -> (T, ...) array; obs[t] is what action t saw."""
    actions: np.ndarray
    """(T, 7) float32 actions."""
    states: np.ndarray
    """(T, S) float64 simulator states before each action."""
    rewards: np.ndarray
    """(T,) float32 rewards."""
    dones: np.ndarray
    """(T,) bool done flags."""
    attrs: dict
    """instruction, task, episode_spec (JSON), seed, failure."""


class FakeEnv:
    """Deterministic toy dynamics with the env's replay interface (`reset(options=...)`, `step`, state)."""

    def __init__(self) -> None:
        self.unwrapped = self
        self._state = np.zeros(STATE_DIM)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Rebuild the episode of `options["episode"]`."""
        spec = (options or {})["episode"]
        self._state = np.random.default_rng(spec["seed"]).normal(size=STATE_DIM)
        return {}, {"episode": spec}

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        """Advance the toy state by the action."""
        self._state = self._state + 0.1 * np.pad(np.asarray(action, np.float64), (0, STATE_DIM - ACTION_DIM))
        return {}, 0.0, False, False, {}

    def get_state(self) -> np.ndarray:
        """Full state (float64, 1-D)."""
        return self._state.copy()

    def set_state(self, state: np.ndarray) -> None:
        """Set the full state."""
        self._state = np.asarray(state, np.float64).copy()

    def close(self) -> None:
        """Nothing to release."""


class FakeCollector:
    """Collector interface over random, seed-determined frames (no simulator)."""

    def __init__(self, env_id: str, env_kwargs: dict) -> None:
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.size = int(env_kwargs.get("image_size", 16))
        self.cameras = tuple(env_kwargs.get("cameras", ("agentview", "wrist")))
        self.depth = env_kwargs.get("obs_mode") == "rgbd"
        self.delay = float(os.environ.get("CSOT_FAKE_DELAY", "0"))
        self.fail_every = int(os.environ.get("CSOT_FAKE_FAIL_EVERY", "4"))

    def collect(self, task: str, seed: int) -> Demo:
        """One fake episode of `task`; fails when `seed % CSOT_FAKE_FAIL_EVERY == 0`."""
        if self.delay:
            time.sleep(self.delay)
        rng = np.random.default_rng(seed)
        length = int(rng.integers(4, 12))
        h = w = self.size
        obs: dict[str, np.ndarray] = {}
        for cam in self.cameras:
            obs[f"{cam}_rgb"] = rng.integers(0, 256, (length, h, w, 3), dtype=np.uint8)
            obs[f"{cam}_mask"] = rng.integers(0, len(MASK_LABELS), (length, h, w), dtype=np.uint8)
            if self.depth:
                obs[f"{cam}_depth"] = rng.uniform(0.1, 3.0, (length, h, w)).astype(np.float32)
                obs[f"{cam}_intrinsics"] = np.tile(np.eye(3, dtype=np.float32), (length, 1, 1))
                obs[f"{cam}_extrinsics"] = np.tile(np.eye(4, dtype=np.float32), (length, 1, 1))
        obs["proprio"] = rng.normal(size=(length, PROPRIO_DIM)).astype(np.float32)
        actions = rng.uniform(-1, 1, (length, ACTION_DIM)).astype(np.float32)
        spec = {
            "task": task,
            "seed": seed,
            "instruction": f"do {task}",
            "scene": {"table": f"wood{seed % 3}", "light": float(seed % 5)},
            "objects": [{"category": ["cube", "mug"][seed % 2], "colour": "red"}],
        }
        env = FakeEnv()
        env.reset(options={"episode": spec})
        states = np.empty((length, STATE_DIM))
        for t in range(length):
            states[t] = env.get_state()
            env.step(actions[t])
        success = self.fail_every <= 0 or seed % self.fail_every != 0
        dones = np.zeros(length, bool)
        dones[-1] = success
        return Demo(
            success=success,
            obs=obs,
            actions=actions,
            states=states,
            rewards=dones.astype(np.float32),
            dones=dones,
            attrs={
                "instruction": spec["instruction"],
                "task": task,
                "episode_spec": json.dumps(spec),
                "seed": seed,
                "failure": None if success else "timeout",
            },
        )

    def close(self) -> None:
        """Nothing to release."""


class RandomActionCollector:
    """Collector interface over the real env driven by seeded random actions (every episode "succeeds").

    Exercises the whole pipeline on the simulator - rendering, writing, replay - without the scripted
    experts; its demos are not demonstrations of anything.
    """

    steps = 20
    """Actions per episode."""

    def __init__(self, env_id: str, env_kwargs: dict) -> None:
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self._envs: dict[str, object] = {}

    def _env(self, task: str):
        if task not in self._envs:
            import gymnasium

            import csot_bench  # noqa: F401  (registers the ids)

            self._envs[task] = gymnasium.make(self.env_id, task=task, disable_env_checker=True, **self.env_kwargs)
        return self._envs[task]

    def collect(self, task: str, seed: int) -> Demo:
        """Reset to the episode of `seed` and take `steps` random actions of a quarter of full scale."""
        env = self._env(task)
        obs, info = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        frames: dict[str, list] = {k: [] for k, v in obs.items() if isinstance(v, np.ndarray)}
        actions, states, rewards, dones = [], [], [], []
        for _ in range(self.steps):
            action = (0.25 * rng.uniform(-1, 1, ACTION_DIM)).astype(np.float32)
            for key in frames:
                frames[key].append(obs[key])
            states.append(env.unwrapped.get_state())
            obs, reward, terminated, truncated, _ = env.step(action)
            actions.append(action)
            rewards.append(reward)
            dones.append(terminated)
            if terminated or truncated:
                break
        spec = info["episode_spec"] if "episode_spec" in info else info["episode"]
        spec = spec if isinstance(spec, str) else json.dumps(spec)
        return Demo(
            success=True,
            obs={k: np.stack(v) for k, v in frames.items()},
            actions=np.stack(actions),
            states=np.stack(states).astype(np.float64),
            rewards=np.asarray(rewards, np.float32),
            dones=np.asarray(dones, bool),
            attrs={
                "instruction": obs["instruction"],
                "task": task,
                "episode_spec": spec,
                "seed": seed,
                "failure": None,
            },
        )

    def close(self) -> None:
        """Close the envs."""
        for env in self._envs.values():
            env.close()
        self._envs.clear()
