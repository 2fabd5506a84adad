"""Experts of the external suites, in a table keyed by (suite, task): Meta-World's own scripted policies
(`metaworld.policies.ENV_POLICY_MAP`) and a phase-based scripted Fetch expert, both acting on the native state.

`make_expert(suite, task, rng).act(env)` gives the next native action for the env's current step (`env` is the
unwrapped `ExternalSceneEnv`; experts read `env.native_state()` and, for Fetch, the goal in `env.native`).
"""

from __future__ import annotations

import numpy as np

from csot_bench.external.fetch_expert import FetchExpert


class MetaWorldExpert:
    """Meta-World's scripted policy of a task, reading the native 39-D goal-observable state."""

    def __init__(self, task: str, rng: np.random.Generator | None = None):
        from metaworld.policies import ENV_POLICY_MAP

        if task not in ENV_POLICY_MAP:
            raise ValueError(f"Meta-World has no scripted policy for {task!r}; valid: {sorted(ENV_POLICY_MAP)}")
        self.policy = ENV_POLICY_MAP[task]()
        self.phase = "scripted"

    def act(self, env) -> np.ndarray:
        return np.clip(self.policy.get_action(env.native_state()), -1.0, 1.0).astype(np.float32)


EXPERTS = {"metaworld-scene": MetaWorldExpert, "fetch-scene": FetchExpert}
"""Suite -> expert class (constructed with the task and an rng)."""


def make_expert(suite: str, task: str, rng: np.random.Generator | None = None):
    if suite not in EXPERTS:
        raise ValueError(f"no experts for suite {suite!r}; valid: {sorted(EXPERTS)}")
    return EXPERTS[suite](task, rng)
