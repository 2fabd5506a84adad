"""OpenVLA-OFT baseline (Kim, Finn & Liang, 2025, "Fine-Tuning Vision-Language-Action Models: Optimizing Speed
and Success", arXiv:2502.19645), OpenVLA's optimised fine-tuning recipe, an implicit VLA of Table 1's family.

Kept: OpenVLA's dense token path (SigLIP + DINOv2 patch tokens of every view -> MLP projector -> LLM after the
instruction) plus a proprioception token, and OFT's three changes to decoding: (1) parallel decoding: the LLM
receives chunk_size x action_dim empty action slots after the prefix and fills them all in one forward pass, the
slots attending to each other bidirectionally (causal attention elsewhere); (2) action chunking; (3) continuous
actions from an MLP head over the slots' final hidden states, trained with an L1 loss (no bins, no CE).

Changed for the small scale: Llama-2-7B and the Prismatic encoders -> tiny random Qwen3 / SigLIP / DINOv2
(`*_path` loads real ones), FiLM language conditioning of the vision tower (OFT+) is left out, and the slots
carry learned per-slot embeddings (OFT feeds zero embeddings and relies on the pretrained LLM's positions).
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from trirelvla_agent.policies.common.backbones import build_qwen3
from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.encoders import PatchEncoder
from trirelvla_agent.policies.common.heads import Projector
from trirelvla_agent.policies.common.llm import bidirectional_tail, causal_allowed, positions, run_llm
from trirelvla_agent.policies.common.losses import l1_action_loss
from trirelvla_agent.policies.openvla_oft.configuration_openvla_oft import OpenVLAOFTConfig


class MLPResNetHead(nn.Module):
    """OFT's action head: per chunk step, the action_dim slot states (B, T, A*D) -> an action (B, T, A)."""

    def __init__(self, d_in: int, d: int, action_dim: int, blocks: int = 2) -> None:
        super().__init__()
        self.inp = nn.Sequential(nn.LayerNorm(d_in), nn.Linear(d_in, d))
        self.blocks = nn.ModuleList(
            nn.Sequential(nn.LayerNorm(d), nn.Linear(d, d), nn.ReLU(), nn.Linear(d, d)) for _ in range(blocks)
        )
        self.out = nn.Sequential(nn.LayerNorm(d), nn.Linear(d, action_dim))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.inp(x)
        for blk in self.blocks:
            h = h + blk(h)
        return self.out(h)


class OpenVLAOFTPolicy(BaselinePolicy):
    """Prefix [instruction || visual || proprio] + T*A action slots -> one forward -> (B, T, A) actions."""

    config_class = OpenVLAOFTConfig

    def __init__(self, config: OpenVLAOFTConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.encoder = PatchEncoder(config, use_dinov2=True)
        self.llm = build_qwen3(config.backbones["qwen3"], config.qwen3_path)
        D = self.llm.config.hidden_size
        self.projector = Projector(self.encoder.out_dim, D)
        self.proprio_proj = Projector(config.proprio_dim, D) if config.use_proprio else None
        n_slots = config.chunk_size * config.action_dim
        self.action_slots = nn.Parameter(torch.randn(n_slots, D) * D**-0.5)
        self.head = MLPResNetHead(config.action_dim * D, config.head_dim, config.action_dim)

    def _predict(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        cfg = self.config
        vis = self.projector(self.encoder(b["images"][:, -1]))  # (B, V*P, D)
        text = self.llm.get_input_embeddings()(b["input_ids"])  # (B, L, D)
        B = text.shape[0]
        parts = [text, vis]
        if self.proprio_proj is not None:
            parts.append(self.proprio_proj(b["proprio_norm"][:, -1]).unsqueeze(1))  # (B, 1, D)
        n_slots = self.action_slots.shape[0]
        parts.append(self.action_slots.unsqueeze(0).expand(B, -1, -1))  # (B, T*A, D)
        h = torch.cat(parts, dim=1)
        valid = torch.cat([b["attention_mask"], b["attention_mask"].new_ones(B, h.shape[1] - text.shape[1])], 1)
        allowed = bidirectional_tail(causal_allowed(valid), n_slots)  # parallel decoding
        states = run_llm(self.llm, h, allowed, positions(valid))[:, -n_slots:]  # (B, T*A, D)
        states = states.reshape(B, cfg.chunk_size, cfg.action_dim * states.shape[-1])  # (B, T, A*D)
        return self.head(states)  # (B, T, A) normalised

    def compute_loss(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        loss = l1_action_loss(self._predict(b), b["actions"], b.get("action_is_pad"))
        return loss, {"loss_l1": float(loss.detach())}

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        return self._predict(b)
