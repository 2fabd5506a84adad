"""Object-hand-task triadic representation (paper §3.1, eq. triadic_representation).

Z_o = Ground(F_v): learnable object queries Q_o cross-attend the 3D visual latent,
    Z_o = Softmax(Q_o W_q^o (F_v W_k^o)^T / sqrt(d)) F_v W_v^o.
Z_h = Anchor(F_v, F_p): the proprioception embedding is the query,
    Z_h = Softmax(F_p W_q^h (F_v W_k^h)^T / sqrt(d)) F_v W_v^h.
Z_t = Decomp(F_l): four category queries (action, role, constraint, stage) over F~_l = F_l W_t,
    alpha^m = Softmax(q_t^m F~_l^T / sqrt(d_t)),  z_t^m = alpha^m F~_l.
Each operator also returns its attention map A (a distribution over the visual tokens) and the attention-
weighted 3D position and spread of the token, used for the graph's edge geometry and the auxiliary losses.
"""

from __future__ import annotations

import math

import torch
from torch import nn

TASK_CATEGORIES = ("action", "role", "constraint", "stage")


def attention_geometry(attn: torch.Tensor, pos: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Attention-weighted 3D position and spatial covariance of tokens.

    Args:
        attn: (B, Q, N) rows are distributions over the N visual tokens. pos: (B, N, 3) world positions.
    Returns:
        mean (B, Q, 3) and the 6 unique entries of the covariance (B, Q, 6) (xx, yy, zz, xy, xz, yz).
    """
    mean = attn @ pos  # (B, Q, 3)
    centred = pos[:, None, :, :] - mean[:, :, None, :]  # (B, Q, N, 3)
    cov = torch.einsum("bqn,bqni,bqnj->bqij", attn, centred, centred)  # (B, Q, 3, 3)
    iu = torch.tensor([[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]], device=pos.device)
    return mean, cov[:, :, iu[0], iu[1]]


class SingleHeadCrossAttention(nn.Module):
    """Softmax(Q W_q (X W_k)^T / sqrt(d)) X W_v, returning the output (B, Q, d) and the map (B, Q, N)."""

    def __init__(self, d: int) -> None:
        super().__init__()
        self.w_q, self.w_k, self.w_v = nn.Linear(d, d), nn.Linear(d, d), nn.Linear(d, d)
        self.scale = 1.0 / math.sqrt(d)

    def forward(self, q: torch.Tensor, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        logits = self.w_q(q) @ self.w_k(x).transpose(1, 2) * self.scale  # (B, Q, N)
        attn = logits.softmax(dim=-1)
        return attn @ self.w_v(x), attn


class ObjectGrounding(nn.Module):
    """Ground(F_v): learnable object queries attend the visual latent."""

    def __init__(self, d: int, n_queries: int) -> None:
        super().__init__()
        self.queries = nn.Parameter(torch.randn(n_queries, d) * d**-0.5)  # Q_o
        self.attn = SingleHeadCrossAttention(d)

    def forward(self, f_v: torch.Tensor, pos: torch.Tensor) -> dict[str, torch.Tensor]:
        # f_v: (B, N, d) -> Z_o (B, N_o, d), A_o (B, N_o, N)
        q = self.queries.unsqueeze(0).expand(f_v.shape[0], -1, -1)
        z, a = self.attn(q, f_v)
        mean, cov = attention_geometry(a, pos)
        return {"Z": z, "A": a, "pos": mean, "cov": cov}


class HandAnchor(nn.Module):
    """Anchor(F_v, F_p): the proprioception embedding queries the visual latent (one hand token).

    With `use_proprio=False` (paper Table 5, "w/o Proprio") the query is a learnable vector instead.
    """

    def __init__(self, d: int, use_proprio: bool = True) -> None:
        super().__init__()
        self.use_proprio = use_proprio
        self.query = None if use_proprio else nn.Parameter(torch.randn(1, d) * d**-0.5)
        self.attn = SingleHeadCrossAttention(d)

    def forward(self, f_v: torch.Tensor, f_p: torch.Tensor, pos: torch.Tensor) -> dict[str, torch.Tensor]:
        # f_p: (B, d) -> Z_h (B, 1, d), A_h (B, 1, N)
        q = f_p[:, None, :] if self.use_proprio else self.query.unsqueeze(0).expand(f_v.shape[0], -1, -1)
        z, a = self.attn(q, f_v)
        mean, cov = attention_geometry(a, pos)
        return {"Z": z, "A": a, "pos": mean, "cov": cov}


class TaskDecomposition(nn.Module):
    """Decomp(F_l): four learnable category queries (action, role, constraint, stage) over the text."""

    def __init__(self, d: int) -> None:
        super().__init__()
        self.w_t = nn.Linear(d, d, bias=False)  # W_t
        self.queries = nn.Parameter(torch.randn(len(TASK_CATEGORIES), d) * d**-0.5)  # q_t^m
        self.scale = 1.0 / math.sqrt(d)

    def forward(self, f_l: torch.Tensor, text_mask: torch.Tensor) -> dict[str, torch.Tensor]:
        # f_l: (B, L, d), text_mask: (B, L) 1 for tokens -> Z_t (B, 4, d), alpha (B, 4, L)
        f = self.w_t(f_l)
        logits = torch.einsum("md,bld->bml", self.queries, f) * self.scale
        logits = logits.masked_fill(~text_mask.bool()[:, None, :], torch.finfo(logits.dtype).min)
        alpha = logits.softmax(dim=-1)
        return {"Z": alpha @ f, "A": alpha}


class TriadicRepresentation(nn.Module):
    """The three operators of eq. triadic_representation, for the components kept (paper Table 3)."""

    def __init__(self, d: int, n_object_queries: int, components: tuple[str, ...], hand_proprio: bool) -> None:
        super().__init__()
        self.components = components
        self.ground = ObjectGrounding(d, n_object_queries) if "object" in components else None
        self.anchor = HandAnchor(d, hand_proprio) if "hand" in components else None
        self.decomp = TaskDecomposition(d) if "task" in components else None

    def forward(self, emb: dict[str, torch.Tensor], text_mask: torch.Tensor) -> dict[str, dict[str, torch.Tensor]]:
        out: dict[str, dict[str, torch.Tensor]] = {}
        if self.ground is not None:
            out["object"] = self.ground(emb["F_v"], emb["pos"])
        if self.anchor is not None:
            out["hand"] = self.anchor(emb["F_v"], emb["F_p"], emb["pos"])
        if self.decomp is not None:
            out["task"] = self.decomp(emb["F_l"], text_mask)
        return out
