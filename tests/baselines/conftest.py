"""Shared fixtures of the baseline tests: a tiny demo file (the agent tests' generator) and micro policies.

`MICRO` shrinks the backbones below the `tiny` preset (32-pixel patches, width 32) so that every baseline trains
in seconds on two shared cores; each keeps its defining mechanism.
"""

from __future__ import annotations

import os

os.environ["HF_HUB_OFFLINE"] = "1"
os.environ["TRANSFORMERS_OFFLINE"] = "1"

import pytest  # noqa: E402
import torch  # noqa: E402

from tests.agent.fixtures import write_demo_file  # noqa: E402
from trirelvla_agent.data import DemoWindowDataset  # noqa: E402
from trirelvla_agent.policies.factory import get_policy_class, make_policy_config  # noqa: E402

torch.set_num_threads(2)

IMAGE_AGENTS = (
    "openvla", "openvla-oft", "diffusion-policy", "octo", "semanticvla", "cogvla", "cogact", "spatialvla", "coa-vla",
)  # fmt: skip
RL_AGENTS = ("sb3-sac", "sb3-ppo")

_VIT = dict(hidden_size=32, intermediate_size=64, num_hidden_layers=1, num_attention_heads=2, image_size=128,
            patch_size=32)  # fmt: skip
MICRO_BACKBONES = {
    "siglip": dict(_VIT),
    "dinov2": {**{k: v for k, v in _VIT.items() if k != "intermediate_size"}, "mlp_ratio": 2},
    "qwen3": dict(vocab_size=30522, hidden_size=32, intermediate_size=64, num_hidden_layers=2, num_attention_heads=2,
                  num_key_value_heads=1, head_dim=16, max_position_embeddings=256),
}  # fmt: skip
MICRO: dict[str, dict] = {
    "openvla": {"backbones": MICRO_BACKBONES},
    "openvla-oft": {"backbones": MICRO_BACKBONES, "chunk_size": 4, "n_action_steps": 4, "head_dim": 64},
    "diffusion-policy": {"chunk_size": 8, "n_action_steps": 4, "vision_channels": 8, "keypoints": 8,
                         "vision_dim": 16, "down_dims": (16, 32), "step_embed_dim": 16, "lang_dim": 8},
    "octo": {"d_model": 32, "head_dim": 64, "head_blocks": 2},
    "semanticvla": {"backbones": MICRO_BACKBONES, "chunk_size": 4, "n_action_steps": 4, "top_k": 8,
                    "action_head_dim": 32},
    "cogvla": {"backbones": MICRO_BACKBONES, "chunk_size": 4, "n_action_steps": 4, "n_agg_tokens": 8},
    "cogact": {"backbones": MICRO_BACKBONES, "chunk_size": 4, "n_action_steps": 1, "dit_dim": 32,
               "repeated_diffusion_steps": 2},
    "spatialvla": {"backbones": MICRO_BACKBONES, "chunk_size": 2, "n_action_steps": 2, "n_bins": 16},
    "coa-vla": {"backbones": MICRO_BACKBONES, "chunk_size": 4, "n_action_steps": 4, "chain_dim": 32,
                "action_head_dim": 32},
}  # fmt: skip
"""Config overrides of the test-sized version of each image baseline."""


@pytest.fixture(scope="session")
def demo_file(tmp_path_factory) -> str:
    return write_demo_file(str(tmp_path_factory.mktemp("demos") / "demos.hdf5"), n_demos=2, T=12, seed=0)


@pytest.fixture(scope="session")
def tokenizer():
    from trirelvla_agent.policies.common.backbones import build_tokenizer

    return build_tokenizer()


def micro_config(name: str, **overrides):
    return make_policy_config(name, "tiny", **{**MICRO[name], **overrides})


@pytest.fixture()
def make_policy(demo_file, tokenizer):
    """(name, seed, **overrides) -> (micro policy with the data's normalisation, its dataset)."""

    def make(name: str, seed: int = 0, **overrides):
        cfg = micro_config(name, **overrides)
        torch.manual_seed(seed)
        policy = get_policy_class(name)(cfg, tokenizer=tokenizer)
        ds = DemoWindowDataset(
            [demo_file], action_horizon=cfg.chunk_size, obs_horizon=cfg.obs_horizon, keys=policy.dataset_keys
        )
        policy.set_normalization(ds.stats)
        return policy, ds

    return make
