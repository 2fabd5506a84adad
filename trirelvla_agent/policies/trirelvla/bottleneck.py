"""Relational bottleneck (paper §3.3, eq. relational_bottleneck).

alpha_{k,i} = Softmax_i(w_k^T v^_i),  r_k = sum_i alpha_{k,i} v^_i,  R = [r_1 || ... || r_K]:
attention pooling of the |V| relation-enhanced nodes into K relational tokens.
"""

from __future__ import annotations

import torch
from torch import nn


class RelationalBottleneck(nn.Module):
    """(B, N, d) nodes -> (B, K, d) bottleneck tokens, and the pooling weights (B, K, N)."""

    def __init__(self, d: int, k: int) -> None:
        super().__init__()
        self.w = nn.Linear(d, k, bias=False)  # rows are w_k

    def forward(self, nodes: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        alpha = self.w(nodes).transpose(1, 2).softmax(dim=-1)  # (B, K, N), softmax over nodes i
        return alpha @ nodes, alpha
