"""What `csot-eval` needs to run the external suites: the env for a list, and the action-space check.

    from csot_bench.external import eval_support, lists
    for suite, split, level in lists.all_lists():           # or the (suite, split, level) a run selects
        episodes = lists.load_list(suite, split, level)      # checksum-verified ExternalEpisode list
        digest = lists.list_checksum(suite, split, level)
    eval_support.check_action_fit(suite, agent_action_dim)  # ValueError naming both sizes when they differ
    env = gymnasium.make(*eval_support.env_for(suite, split, obs_mode=..., image_size=..., cameras=...))
    obs, info = env.reset(options={"episode": episode})     # bit-for-bit rebuild; info["factors"] as core
An `ExternalEpisode` has the `task`, `instruction`, `seed` and `max_steps` attributes the core runner reads.
"""

from __future__ import annotations

from csot_bench.external.lists import EXTERNAL_SUITES
from csot_bench.external.registration import EXTERNAL_SUITE_IDS

ACTION_DIMS = {"metaworld-scene": 4, "fetch-scene": 4}
"""Native action size of each external suite (end-effector displacement x, y, z + gripper)."""


def is_external(suite: str) -> bool:
    return suite in EXTERNAL_SUITES


def check_action_fit(suite: str, action_dim: int) -> None:
    """Raise ValueError, saying why, when an agent's action size does not fit the suite's native action space."""
    if suite not in ACTION_DIMS:
        raise ValueError(f"unknown external suite {suite!r}; valid: {list(ACTION_DIMS)}")
    if int(action_dim) != ACTION_DIMS[suite]:
        raise ValueError(
            f"the agent acts in {action_dim}-D but {suite} ({EXTERNAL_SUITE_IDS[suite]}) keeps its simulator's native "
            f"{ACTION_DIMS[suite]}-D action space (end-effector displacement x, y, z + gripper); this agent cannot be "
            f"evaluated on it (the core suites' 7-D end-effector deltas include a rotation these robots do not take)")


def env_for(suite: str, split: str, **kwargs) -> tuple[str, dict]:
    """(env id, make kwargs) of the env that replays `suite`'s `split` lists (one env serves every level)."""
    if suite not in EXTERNAL_SUITE_IDS:
        raise ValueError(f"unknown external suite {suite!r}; valid: {list(EXTERNAL_SUITE_IDS)}")
    return EXTERNAL_SUITE_IDS[suite], {"split": split, **kwargs}
