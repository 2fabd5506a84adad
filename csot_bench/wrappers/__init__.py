"""Gymnasium wrappers for the CSOT envs, one concern each.

- `DropMasks`: remove the `<cam>_mask` label images (what csot-eval withholds from agents).
- `DropInstruction` / `EncodeInstruction`: remove the instruction string, or replace it by fixed-length token
  ids, so that the observation holds arrays only (Stable-Baselines3's `MultiInputPolicy`, batched vector envs).
- `DenseReward`: a distance-shaped reward for RL on the core suites.

For example, an image env that Stable-Baselines3 trains on directly:

    import gymnasium as gym
    import csot_bench
    from csot_bench.wrappers import DropMasks, EncodeInstruction

    env = EncodeInstruction(DropMasks(gym.make("CSOT/Scene-v0", image_size=64)))
"""

from csot_bench.wrappers.dense_reward import DenseReward
from csot_bench.wrappers.drop_masks import DropMasks, is_mask_key, without_masks
from csot_bench.wrappers.instruction import DropInstruction, EncodeInstruction, decode_instruction, encode_instruction

__all__ = [
    "DenseReward",
    "DropInstruction",
    "DropMasks",
    "EncodeInstruction",
    "decode_instruction",
    "encode_instruction",
    "is_mask_key",
    "without_masks",
]
