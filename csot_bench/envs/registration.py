"""Every `register()` call of CSOT-Bench, and nothing else."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from csot_bench.external.registration import register_external_envs

SUITE_IDS = {"scene": "CSOT/Scene-v0", "object": "CSOT/Object-v0", "task": "CSOT/Task-v0", "compound": "CSOT/Compound-v0"}
MAX_EPISODE_STEPS = 200
"""The longest task step limit; each episode also ends at its own task's limit (`EpisodeSpec.max_steps`)."""


def register_envs() -> None:
    for suite, env_id in SUITE_IDS.items():
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="csot_bench.envs.suite:SuiteEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"suite": suite, "split": "train"},
        )


register_envs()
register_external_envs()  # CSOT/MetaWorld-Scene-v0, CSOT/Fetch-Scene-v0 (their packages load only on make)
