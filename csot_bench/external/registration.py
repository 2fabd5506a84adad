"""Every `register()` call of the external suites, and nothing else.

`register_external_envs()` is called at the end of `csot_bench.envs.registration`; the envs import metaworld and
gymnasium-robotics (the optional extra `external`) only when made, so registering costs nothing without them.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

EXTERNAL_SUITE_IDS = {"metaworld-scene": "CSOT/MetaWorld-Scene-v0", "fetch-scene": "CSOT/Fetch-Scene-v0"}
ENTRY_POINTS = {
    "metaworld-scene": "csot_bench.external.metaworld_scene:MetaWorldSceneEnv",
    "fetch-scene": "csot_bench.external.fetch_scene:FetchSceneEnv",
}
MAX_EPISODE_STEPS = {"metaworld-scene": 500, "fetch-scene": 100}
"""The longest task horizon of each suite; each episode also ends at its own `max_steps`."""


def register_external_envs() -> None:
    for suite, env_id in EXTERNAL_SUITE_IDS.items():
        if env_id in registry:
            continue
        register(id=env_id, entry_point=ENTRY_POINTS[suite], max_episode_steps=MAX_EPISODE_STEPS[suite],
                 kwargs={"split": "train"})
