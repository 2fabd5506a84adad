"""Running the Qwen3 decoder of `trirelvla_agent.policies.common.backbones` with an explicit attention pattern.

`Qwen3Model.forward` takes a precomputed mask mapping `{"full_attention": (B, 1, S, S)}` as its
`attention_mask`; an additive float mask works for both the `sdpa` and the `eager` kernels. This lets a
baseline choose its pattern (causal with padding for OpenVLA; bidirectional action tokens for OpenVLA-OFT and
CogVLA) and run the layers in two parts with tokens dropped in between (CogVLA's in-LLM pruning).
"""

from __future__ import annotations

import torch
from torch import nn


def causal_allowed(valid: torch.Tensor) -> torch.Tensor:
    """valid: (B, S) 1 = real token -> allowed (B, S, S): query i may attend key j <= i if j is real."""
    S = valid.shape[1]
    causal = torch.ones(S, S, dtype=torch.bool, device=valid.device).tril()
    allowed = causal.unsqueeze(0) & valid.bool().unsqueeze(1)
    return allowed | torch.eye(S, dtype=torch.bool, device=valid.device)  # padding queries see themselves


def bidirectional_tail(allowed: torch.Tensor, n_tail: int) -> torch.Tensor:
    """Let the last `n_tail` tokens (the action tokens) attend to each other in both directions."""
    out = allowed.clone()
    out[:, -n_tail:, -n_tail:] = True
    return out


def positions(valid: torch.Tensor) -> torch.Tensor:
    """Position ids (B, S) that skip left padding."""
    return (valid.long().cumsum(-1) - 1).clamp_min(0)


def llm_layers(
    llm: nn.Module, h: torch.Tensor, allowed: torch.Tensor, pos: torch.Tensor, start: int = 0, end: int | None = None
) -> torch.Tensor:
    """Decoder layers [start, end) over h (B, S, D) with attention pattern `allowed` (B, S, S); no final norm."""
    mask = torch.zeros(allowed.shape, dtype=h.dtype, device=h.device)
    mask = mask.masked_fill(~allowed, torch.finfo(h.dtype).min).unsqueeze(1)  # (B, 1, S, S) additive
    rope = llm.rotary_emb(h, pos)
    n = llm.config.num_hidden_layers
    for layer in llm.layers[start : n if end is None else end]:
        h = layer(h, attention_mask=mask, position_embeddings=rope, position_ids=pos, use_cache=False)
    return h


def run_llm(llm: nn.Module, h: torch.Tensor, allowed: torch.Tensor, pos: torch.Tensor) -> torch.Tensor:
    """All decoder layers and the final norm: (B, S, D) -> last hidden states (B, S, D)."""
    return llm.norm(llm_layers(llm, h, allowed, pos))
