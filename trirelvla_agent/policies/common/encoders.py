"""Observation encoders shared by the baselines (SigLIP / DINOv2 from `trirelvla_agent.policies.common.backbones`).

- `PatchEncoder`: per-view patch tokens of SigLIP and DINOv2 on one grid, channel-fused as in Prismatic /
  OpenVLA (Karamcheti et al. 2024; Kim et al. 2024), or kept apart (SemanticVLA prunes SigLIP tokens and
  aggregates DINOv2 ones). Same preprocessing as TriRelVLA's `MultimodalEmbedding`, without the 3D positions.
- `TextEmbedding`: a learned WordPiece embedding for the baselines that have no LLM (Diffusion Policy, Octo).
- `masked_mean`: mean over valid tokens.
- `select_top_k`: the k best-scored tokens, gated by their score (SemanticVLA's selection, CogVLA's pruning).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from trirelvla_agent.policies.common.backbones import build_dinov2, build_siglip

_SIGLIP_MEAN, _SIGLIP_STD = (0.5, 0.5, 0.5), (0.5, 0.5, 0.5)
_DINO_MEAN, _DINO_STD = (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """x: (B, L, D), mask: (B, L) 1 = valid -> (B, D)."""
    m = mask.to(x.dtype).unsqueeze(-1)
    return (x * m).sum(1) / m.sum(1).clamp_min(1.0)


def select_top_k(tokens: torch.Tensor, scores: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """tokens (B, N, D), scores (B, N) -> the k best tokens in their original order, gated by sigmoid(score)
    (B, k, D), and their indices (B, k)."""
    idx = scores.topk(min(k, scores.shape[1]), dim=1).indices.sort(dim=1).values  # (B, k)
    kept = tokens.gather(1, idx.unsqueeze(-1).expand(-1, -1, tokens.shape[-1]))
    gate = torch.sigmoid(scores.gather(1, idx)).unsqueeze(-1)
    return kept * gate, idx


def _resize(x: torch.Tensor, size: int) -> torch.Tensor:
    if x.shape[-2:] == (size, size):
        return x
    return F.interpolate(x, size=(size, size), mode="bilinear", align_corners=False)


class PatchEncoder(nn.Module):
    """(B, V, 3, H, W) in [0, 1] -> SigLIP tokens (B, V*P, Ds) and DINOv2 tokens (B, V*P, Dg) on SigLIP's grid."""

    def __init__(self, config, use_dinov2: bool = True, attn: str = "sdpa") -> None:
        super().__init__()
        bb = config.backbones
        self.siglip = build_siglip(bb["siglip"], config.siglip_path, attn)
        self.dinov2 = build_dinov2(bb["dinov2"], config.dinov2_path, attn) if use_dinov2 else None
        self.grid = bb["siglip"]["image_size"] // bb["siglip"]["patch_size"]
        self.d_sem = self.siglip.config.hidden_size
        self.d_geo = self.dinov2.config.hidden_size if self.dinov2 is not None else 0
        self.view_embed = nn.Parameter(torch.zeros(len(config.cameras), self.d_sem + self.d_geo))
        for name, mean, std in (("sem", _SIGLIP_MEAN, _SIGLIP_STD), ("geo", _DINO_MEAN, _DINO_STD)):
            self.register_buffer(f"{name}_mean", torch.tensor(mean).view(1, 3, 1, 1), persistent=False)
            self.register_buffer(f"{name}_std", torch.tensor(std).view(1, 3, 1, 1), persistent=False)

    @property
    def out_dim(self) -> int:
        return self.d_sem + self.d_geo

    def tokens_per_view(self) -> int:
        return self.grid * self.grid

    def encode(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        B, V = images.shape[:2]
        x = images.flatten(0, 1).contiguous()  # (B*V, 3, H, W); conv backward crashed on strided input
        s_in = _resize(x, self.siglip.config.image_size)
        f_sem = self.siglip(pixel_values=(s_in - self.sem_mean) / self.sem_std).last_hidden_state  # (B*V, P, Ds)
        f_sem = (f_sem + self.view_embed[:, : self.d_sem].repeat(B, 1).unsqueeze(1)).reshape(B, -1, self.d_sem)
        if self.dinov2 is None:
            return f_sem, None
        g_in = _resize(x, self.dinov2.config.image_size)
        f_geo = self.dinov2(pixel_values=(g_in - self.geo_mean) / self.geo_std).last_hidden_state[:, 1:]  # no CLS
        gg = int(round(math.sqrt(f_geo.shape[1])))
        if gg != self.grid:  # bring DINOv2's grid onto SigLIP's
            m = f_geo.transpose(1, 2).reshape(B * V, -1, gg, gg)
            f_geo = F.interpolate(m, size=(self.grid, self.grid), mode="bilinear", align_corners=False)
            f_geo = f_geo.flatten(2).transpose(1, 2)
        f_geo = f_geo + self.view_embed[:, self.d_sem :].repeat(B, 1).unsqueeze(1)
        return f_sem, f_geo.reshape(B, -1, self.d_geo)  # (B, V*P, Ds), (B, V*P, Dg)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """Channel-fused tokens (B, V*P, Ds + Dg)."""
        f_sem, f_geo = self.encode(images)
        return f_sem if f_geo is None else torch.cat([f_sem, f_geo], dim=-1)


class TextEmbedding(nn.Module):
    """Learned WordPiece embedding: ids (B, L) -> tokens (B, L, d) (pad id 0 maps to a zero vector)."""

    def __init__(self, vocab_size: int, d: int) -> None:
        super().__init__()
        self.embed = nn.Embedding(vocab_size, d, padding_idx=0)
        nn.init.normal_(self.embed.weight, std=d**-0.5)
        with torch.no_grad():
            self.embed.weight[0].zero_()

    def forward(self, ids: torch.Tensor) -> torch.Tensor:
        return self.embed(ids)
