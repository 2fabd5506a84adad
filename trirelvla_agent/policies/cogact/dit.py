"""CogACT's action module: a small diffusion transformer (Peebles & Xie 2023) over an action chunk, conditioned by
adaLN-Zero on [diffusion-step embedding + cognition feature], with the cognition feature also as the first token."""

from __future__ import annotations

import torch
from torch import nn

from trirelvla_agent.policies.common.diffusion import timestep_embedding


def modulate(x: torch.Tensor, shift: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    """adaLN: x (B, S, d) * (1 + scale) + shift, shift and scale (B, d)."""
    return x * (1.0 + scale.unsqueeze(1)) + shift.unsqueeze(1)


class DiTBlock(nn.Module):
    """Self-attention and MLP, each pre-normalised, modulated and gated by the condition (adaLN-Zero)."""

    def __init__(self, d: int, heads: int) -> None:
        super().__init__()
        self.norm1 = nn.LayerNorm(d, elementwise_affine=False, eps=1e-6)
        self.attn = nn.MultiheadAttention(d, heads, batch_first=True)
        self.norm2 = nn.LayerNorm(d, elementwise_affine=False, eps=1e-6)
        self.mlp = nn.Sequential(nn.Linear(d, 4 * d), nn.GELU(approximate="tanh"), nn.Linear(4 * d, d))
        self.ada = nn.Sequential(nn.SiLU(), nn.Linear(d, 6 * d))
        nn.init.zeros_(self.ada[1].weight)
        nn.init.zeros_(self.ada[1].bias)

    def forward(self, x: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        shift1, scale1, gate1, shift2, scale2, gate2 = self.ada(c).chunk(6, dim=-1)
        h = modulate(self.norm1(x), shift1, scale1)
        x = x + gate1.unsqueeze(1) * self.attn(h, h, h, need_weights=False)[0]
        return x + gate2.unsqueeze(1) * self.mlp(modulate(self.norm2(x), shift2, scale2))


class ActionDiT(nn.Module):
    """eps(x_t, t | cognition): (B, T, A), (B,), (B, d_cond) -> (B, T, A)."""

    def __init__(self, action_dim: int, chunk_size: int, d_cond: int, d: int, layers: int, heads: int) -> None:
        super().__init__()
        self.d = d
        self.x_in = nn.Linear(action_dim, d)
        self.cond_in = nn.Linear(d_cond, d)
        self.t_mlp = nn.Sequential(nn.Linear(d, d), nn.SiLU(), nn.Linear(d, d))
        self.pos = nn.Parameter(torch.randn(chunk_size + 1, d) * 0.02)
        self.blocks = nn.ModuleList(DiTBlock(d, heads) for _ in range(layers))
        self.final_norm = nn.LayerNorm(d, elementwise_affine=False, eps=1e-6)
        self.final_ada = nn.Sequential(nn.SiLU(), nn.Linear(d, 2 * d))
        nn.init.zeros_(self.final_ada[1].weight)
        nn.init.zeros_(self.final_ada[1].bias)
        self.out = nn.Linear(d, action_dim)

    def forward(self, x: torch.Tensor, t: torch.Tensor, cognition: torch.Tensor) -> torch.Tensor:
        cond_tok = self.cond_in(cognition)  # (B, d)
        c = self.t_mlp(timestep_embedding(t, self.d)) + cond_tok  # adaLN condition (B, d)
        h = torch.cat([cond_tok.unsqueeze(1), self.x_in(x)], dim=1) + self.pos  # (B, 1 + T, d)
        for blk in self.blocks:
            h = blk(h, c)
        shift, scale = self.final_ada(c).chunk(2, dim=-1)
        return self.out(modulate(self.final_norm(h), shift, scale))[:, 1:]  # drop the condition token
