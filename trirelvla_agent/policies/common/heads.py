"""Projector and action-chunk head (TriRelVLA paper §3.3, "Conditional Action Generation"; reused by baselines).

`Projector`: an MLP into the LLM's embedding space (TriRelVLA: X_r = MLP(R) of the relational tokens; the LLM runs
over [X_l || X_r] through `inputs_embeds`). `ActionChunkHead` (H) predicts a whole chunk of actions in one forward
pass: learnable chunk queries cross-attend the LLM's output states.
"""

from __future__ import annotations

import torch
from torch import nn


class Projector(nn.Module):
    """MLP: (B, K, d) -> (B, K, D_llm)."""

    def __init__(self, d_in: int, d_llm: int) -> None:
        super().__init__()
        self.mlp = nn.Sequential(nn.Linear(d_in, d_llm), nn.GELU(), nn.Linear(d_llm, d_llm))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.mlp(x)


class ActionChunkHead(nn.Module):
    """H: LLM states (B, S, D_llm) and their mask (B, S) -> a chunk of normalised actions (B, T, action_dim)."""

    def __init__(self, d_llm: int, d: int, chunk_size: int, action_dim: int, heads: int = 4) -> None:
        super().__init__()
        heads = heads if d % heads == 0 else 1
        self.inp = nn.Sequential(nn.LayerNorm(d_llm), nn.Linear(d_llm, d))
        self.queries = nn.Parameter(torch.randn(chunk_size, d) * d**-0.5)
        self.attn = nn.MultiheadAttention(d, heads, batch_first=True)
        self.out = nn.Sequential(nn.LayerNorm(d), nn.Linear(d, d), nn.GELU(), nn.Linear(d, action_dim))

    def forward(self, states: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        kv = self.inp(states)  # (B, S, d)
        q = self.queries.unsqueeze(0).expand(states.shape[0], -1, -1)  # (B, T, d)
        x, _ = self.attn(q, kv, kv, key_padding_mask=~mask.bool(), need_weights=False)
        return self.out(x + q)  # normalised actions (B, T, action_dim); linear, clipped to [-1, 1] at inference
