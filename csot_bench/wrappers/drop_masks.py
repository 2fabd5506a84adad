"""DropMasks: remove the `<cam>_mask` label images from a CSOT env's observations.

The masks (0 background, 1 arm, 2 hand, 3 target, 4 reference, 5 distractor) are supervision for training
auxiliary heads, not something a policy may look at when it is evaluated: csot-eval withholds them from every
non-privileged agent with the same rule (`without_masks`). Wrapping an env in `DropMasks` gives a learner
exactly the observations that evaluation gives it.

    env = DropMasks(gym.make("CSOT/Scene-v0", image_size=64))
    obs, info = env.reset(seed=0)   # agentview_rgb, wrist_rgb, proprio, instruction
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from gymnasium import spaces

MASK_SUFFIX = "_mask"
"""Observation keys ending in this suffix are label masks."""


def is_mask_key(key: str) -> bool:
    """Whether an observation key names a label mask (`<cam>_mask`)."""
    return key.endswith(MASK_SUFFIX)


def without_masks(obs: dict[str, Any]) -> dict[str, Any]:
    """A copy of the observation dict `obs` without its `<cam>_mask` entries (the other values are not copied)."""
    return {k: v for k, v in obs.items() if not is_mask_key(k)}


class DropMasks(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Removes every `<cam>_mask` key from the observation and from `observation_space`.

    Needs a `Dict` observation space (obs_mode "rgb" or "rgbd"); the state mode has no masks to drop.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        space = env.observation_space
        if not isinstance(space, spaces.Dict):
            raise ValueError(f"DropMasks needs a Dict observation space (obs_mode 'rgb' or 'rgbd'), got {space}")
        self.observation_space = spaces.Dict({k: s for k, s in space.spaces.items() if not is_mask_key(k)})

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        return without_masks(observation)
