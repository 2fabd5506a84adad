"""Losses (paper §3.4): L_total = L_act + lambda_o L_obj + lambda_h L_hand.

L_act is the L1 between predicted and ground-truth (normalised) actions over the chunk, padded steps excluded
(`trirelvla_agent.policies.common.losses.l1_action_loss`).
L_obj = BCE(A_o, M_o) and L_hand = BCE(A_h, M_h) compare attention maps with region masks resized to the patch
grid: M_o is labels 3 (target) and 4 (reference), M_h is label 2 (hand). An attention map is a distribution over
the V * g * g visual tokens; it is compared as min(1, A * |M|), which equals M exactly when the attention is uniform
over the mask's patches (a distribution cannot reach 1 on every mask patch). Samples without any mask pixel are
skipped. The losses apply to the grounding/anchor maps and to the node maps of the relational graph.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from csot_bench.labels import HAND, REFERENCE, TARGET

OBJECT_LABELS = (TARGET, REFERENCE)
HAND_LABELS = (HAND,)


def masks_to_grid(masks: torch.Tensor, labels: tuple[int, ...], grid: int) -> torch.Tensor:
    """(B, V, H, W) label maps -> (B, V * grid * grid) float {0, 1}: a patch is on if any of its pixels is."""
    B, V, H, W = masks.shape
    on = torch.zeros_like(masks, dtype=torch.bool)
    for lab in labels:
        on |= masks == lab
    pooled = F.adaptive_max_pool2d(on.float().reshape(B * V, 1, H, W), grid)
    return pooled.reshape(B, V * grid * grid)


def attention_bce(attn: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """attn: (B, Q, N) distributions (averaged over Q); target: (B, N) binary. Mean BCE over samples with a mask."""
    a = attn.mean(dim=1)  # (B, N), still a distribution
    count = target.sum(dim=-1, keepdim=True)  # (B, 1)
    valid = count.squeeze(-1) > 0
    if not bool(valid.any()):
        return attn.sum() * 0.0
    pred = (a * count).clamp(1e-6, 1 - 1e-6)
    bce = F.binary_cross_entropy(pred, target, reduction="none").mean(dim=-1)  # (B,)
    return bce[valid].mean()
