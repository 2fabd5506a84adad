"""CogVLA baseline (Li, Chen et al., 2025, "CogVLA: Cognition-Aligned Vision-Language-Action Model via
Instruction-Driven Routing & Sparsification", arXiv:2508.21046), a structured VLA of the TriRelVLA paper's Table 1.

Kept: the three stages of its instruction-driven routing. (1) EFA-Routing: a few aggregation tokens cross-attend
the fused SigLIP + DINOv2 patch tokens of all views and are modulated by FiLM parameters (gamma, beta) computed
from the instruction, so the visual summary depends on the task. (2) LFP-Routing: inside the LLM, after layer
`prune_layer`, every aggregation token gets an instruction relevance score from its hidden state (a FiLM-
modulated projection compared with the instruction's mean hidden state); only the top `keep_ratio` go through
the remaining layers (gated by the sigmoid of their score, so the router learns from the action loss), the
others are dropped from the sequence. (3) CAtten: causal attention over [instruction || vision || proprio]
and bidirectional attention among the action slots, decoded in parallel into an action chunk (L1 loss).

Changed for the small scale: the 7B OpenVLA-OFT backbone -> tiny random Qwen3 / SigLIP / DINOv2 (`*_path`
loads real ones); one pruning point (CogVLA prunes progressively); learned per-slot action embeddings.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from torch import nn

from trirelvla_agent.policies.cogvla.configuration_cogvla import CogVLAConfig
from trirelvla_agent.policies.common.backbones import build_qwen3
from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.encoders import PatchEncoder, masked_mean, select_top_k
from trirelvla_agent.policies.common.heads import Projector
from trirelvla_agent.policies.common.llm import bidirectional_tail, causal_allowed, llm_layers, positions
from trirelvla_agent.policies.common.losses import l1_action_loss


class FiLM(nn.Module):
    """Instruction (B, D_c) -> x * (1 + gamma) + beta over tokens x (B, N, D)."""

    def __init__(self, d_cond: int, d: int) -> None:
        super().__init__()
        self.net = nn.Linear(d_cond, 2 * d)
        nn.init.zeros_(self.net.weight)
        nn.init.zeros_(self.net.bias)

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        gamma, beta = self.net(cond).unsqueeze(1).chunk(2, dim=-1)  # (B, 1, D) each
        return x * (1.0 + gamma) + beta


class AggregationRouter(nn.Module):
    """EFA-Routing: M aggregation tokens over the patch tokens (B, N, D_v), FiLM-routed by the instruction."""

    def __init__(self, d_vis: int, d: int, n_tokens: int) -> None:
        super().__init__()
        self.inp = nn.Linear(d_vis, d)
        self.queries = nn.Parameter(torch.randn(n_tokens, d) * d**-0.5)
        self.film_q, self.film_out = FiLM(d, d), FiLM(d, d)
        self.attn = nn.MultiheadAttention(d, 2 if d % 2 == 0 else 1, batch_first=True)
        self.out = Projector(d, d)

    def forward(self, patches: torch.Tensor, instr: torch.Tensor) -> torch.Tensor:
        kv = self.inp(patches)  # (B, N, d)
        q = self.film_q(self.queries.unsqueeze(0).expand(kv.shape[0], -1, -1), instr)  # (B, M, d)
        agg, _ = self.attn(q, kv, kv, need_weights=False)
        return self.out(self.film_out(agg + q, instr))  # (B, M, d)


class CogVLAPolicy(BaselinePolicy):
    """[instruction || aggregation tokens || proprio || action slots] through Qwen3, pruned after prune_layer."""

    config_class = CogVLAConfig

    def __init__(self, config: CogVLAConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.encoder = PatchEncoder(config, use_dinov2=True)
        self.llm = build_qwen3(config.backbones["qwen3"], config.qwen3_path)
        D = self.llm.config.hidden_size
        self.router = AggregationRouter(self.encoder.out_dim, D, config.n_agg_tokens)
        self.prune_film = FiLM(D, D)
        self.prune_score = nn.Linear(D, D)
        self.proprio_proj = Projector(config.proprio_dim, D)
        self.action_slots = nn.Parameter(torch.randn(config.chunk_size, D) * D**-0.5)
        self.head = nn.Sequential(nn.LayerNorm(D), nn.Linear(D, D), nn.GELU(), nn.Linear(D, config.action_dim))

    def _predict(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        cfg = self.config
        text = self.llm.get_input_embeddings()(b["input_ids"])  # (B, L, D)
        instr = masked_mean(text, b["attention_mask"])  # (B, D)
        vis = self.router(self.encoder(b["images"][:, -1]), instr)  # (B, M, D)
        B, L, M, T = text.shape[0], text.shape[1], vis.shape[1], cfg.chunk_size
        prop = self.proprio_proj(b["proprio_norm"][:, -1]).unsqueeze(1)  # (B, 1, D)
        h = torch.cat([text, vis, prop, self.action_slots.unsqueeze(0).expand(B, -1, -1)], dim=1)
        valid = torch.cat([b["attention_mask"], b["attention_mask"].new_ones(B, M + 1 + T)], dim=1)
        pos = positions(valid)
        h = llm_layers(self.llm, h, bidirectional_tail(causal_allowed(valid), T), pos, 0, cfg.prune_layer)
        # LFP-Routing: score the visual tokens against the instruction's hidden state, keep the top ones
        text_state = masked_mean(h[:, :L], b["attention_mask"])  # (B, D)
        v = self.prune_film(h[:, L : L + M], instr)
        scores = torch.einsum("bmd,bd->bm", self.prune_score(v), text_state) / math.sqrt(v.shape[-1])  # (B, M)
        keep = max(1, round(cfg.keep_ratio * M))
        kept, idx = select_top_k(h[:, L : L + M], scores, keep)  # (B, keep, D)
        h = torch.cat([h[:, :L], kept, h[:, L + M :]], dim=1)
        pos = torch.cat([pos[:, :L], pos[:, L : L + M].gather(1, idx), pos[:, L + M :]], dim=1)  # positions kept
        valid = torch.cat([valid[:, :L], valid.new_ones(B, keep + 1 + T)], dim=1)
        h = llm_layers(self.llm, h, bidirectional_tail(causal_allowed(valid), T), pos, cfg.prune_layer)
        states = self.llm.norm(h)[:, -T:]  # (B, T, D)
        return self.head(states)  # (B, T, A)

    def compute_loss(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        loss = l1_action_loss(self._predict(b), b["actions"], b.get("action_is_pad"))
        return loss, {"loss_l1": float(loss.detach())}

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        return self._predict(b)
