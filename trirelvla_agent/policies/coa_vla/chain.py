"""The chain of affordances: four stages in order (object, grasp, spatial, movement), each reading the VLM states
with its own query plus the previous stage's hidden state and prediction, so every affordance is conditioned on
the ones before it; each stage's hidden state and prediction become one affordance token for the action head."""

from __future__ import annotations

import torch
from torch import nn

from trirelvla_agent.policies.coa_vla.affordance import AFFORDANCES


class ChainStage(nn.Module):
    """One affordance: query (B, d) reads the context (B, S, d) -> hidden (B, d), prediction (B, size)."""

    def __init__(self, d: int, heads: int, size: int) -> None:
        super().__init__()
        self.attn = nn.MultiheadAttention(d, heads, batch_first=True)
        self.mlp = nn.Sequential(nn.LayerNorm(d), nn.Linear(d, d), nn.GELU(), nn.Linear(d, d))
        self.head = nn.Sequential(nn.LayerNorm(d), nn.Linear(d, size))

    def forward(self, q: torch.Tensor, ctx: torch.Tensor, pad: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = q + self.attn(q.unsqueeze(1), ctx, ctx, key_padding_mask=pad, need_weights=False)[0][:, 0]
        h = h + self.mlp(h)
        return h, self.head(h)


class AffordanceChain(nn.Module):
    """VLM states (B, S, D) and validity (B, S) -> {name: prediction (B, size)} and affordance tokens (B, 4, D)."""

    def __init__(self, d_llm: int, d: int, heads: int) -> None:
        super().__init__()
        sizes = list(AFFORDANCES.values())
        self.ctx = nn.Sequential(nn.LayerNorm(d_llm), nn.Linear(d_llm, d))
        self.queries = nn.Parameter(torch.randn(len(sizes), d) * d**-0.5)
        self.stages = nn.ModuleList(ChainStage(d, heads, s) for s in sizes)
        self.prev = nn.ModuleList(nn.Linear(d + s, d) for s in sizes[:-1])  # stage k-1's (hidden, prediction)
        self.tokens = nn.ModuleList(nn.Linear(d + s, d_llm) for s in sizes)

    def forward(self, states: torch.Tensor, valid: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        ctx, pad = self.ctx(states), ~valid.bool()
        preds: dict[str, torch.Tensor] = {}
        tokens = []
        prev: torch.Tensor | None = None
        for k, (name, stage) in enumerate(zip(AFFORDANCES, self.stages)):
            q = self.queries[k].expand(states.shape[0], -1)
            if prev is not None:
                q = q + self.prev[k - 1](prev)
            h, pred = stage(q, ctx, pad)
            preds[name] = pred
            prev = torch.cat([h, pred], dim=-1)
            tokens.append(self.tokens[k](prev))
        return preds, torch.stack(tokens, dim=1)
