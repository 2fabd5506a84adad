"""Multimodal embedding (paper §3.1, "Multimodal Embedding").

Semantic features F_sem (SigLIP) and geometric features F_geo (DINOv2, the encoder of VGGT) of every view are
fused into one 3D visual latent F_v: each patch token carries the world-frame 3D position of its centre,
back-projected from depth with the pinhole intrinsics K and the world_from_camera extrinsics. The instruction is
tokenized into the LLM's embedding space X_l and the linguistic latent F_l = X_l W_l; proprioception is projected,
F_p = Proj_p(p).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from trirelvla_agent.policies.common.backbones import build_dinov2, build_siglip
from trirelvla_agent.policies.common.geometry import FourierPosition3D, patch_centres_camera
from trirelvla_agent.policies.trirelvla.configuration_trirelvla import TriRelVLAConfig

_SIGLIP_MEAN, _SIGLIP_STD = (0.5, 0.5, 0.5), (0.5, 0.5, 0.5)
_DINO_MEAN, _DINO_STD = (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)


def patch_centres_world(depth: torch.Tensor, K: torch.Tensor, T_wc: torch.Tensor, grid: int) -> torch.Tensor:
    """World-frame 3D position of each patch centre.

    Args:
        depth: (B, V, H, W) metres. K: (B, V, 3, 3) pinhole intrinsics in pixels (OpenCV).
        T_wc: (B, V, 4, 4) world_from_camera, OpenCV camera axes. grid: patches per side.
    Returns:
        (B, V * grid * grid, 3), row-major over the grid of each view, views concatenated.
    """
    B, V = depth.shape[:2]
    p_cam = patch_centres_camera(depth, K, grid)  # (B, V, P, 3)
    R, t = T_wc[..., :3, :3], T_wc[..., :3, 3]
    p_world = torch.einsum("bvij,bvpj->bvpi", R, p_cam) + t[:, :, None, :]  # (B, V, P, 3)
    return p_world.reshape(B, V * grid * grid, 3)


class VisualFusion(nn.Module):
    """F_v = LN(W [F_sem || F_geo]) + PE3D(p) + view embedding, per view, views concatenated."""

    def __init__(self, d_sem: int, d_geo: int, d: int, n_views: int) -> None:
        super().__init__()
        self.proj = nn.Linear(d_sem + d_geo, d)
        self.norm = nn.LayerNorm(d)
        self.pos3d = FourierPosition3D(d)
        self.view_embed = nn.Parameter(torch.zeros(n_views, d))

    def forward(self, f_sem: torch.Tensor, f_geo: torch.Tensor, pos: torch.Tensor) -> torch.Tensor:
        # f_sem: (B, V, P, Ds), f_geo: (B, V, P, Dg), pos: (B, V*P, 3) -> (B, V*P, d)
        B, V, P, _ = f_sem.shape
        x = self.norm(self.proj(torch.cat([f_sem, f_geo], dim=-1))) + self.view_embed[None, :, None, :]
        return x.reshape(B, V * P, -1) + self.pos3d(pos)


class MultimodalEmbedding(nn.Module):
    """Encoders (frozen in every stage) and the trainable fusion, language and proprioception projections."""

    def __init__(self, config: TriRelVLAConfig, attn: str = "sdpa") -> None:
        super().__init__()
        self.config = config
        bb = config.backbones
        self.semantic_encoder = build_siglip(bb["siglip"], config.siglip_path, attn)
        self.geometric_encoder = build_dinov2(bb["dinov2"], config.dinov2_path, attn)
        self.llm_embed_dim = self._llm_dim(config)
        d_sem = self.semantic_encoder.config.hidden_size
        d_geo = self.geometric_encoder.config.hidden_size
        self.fusion = VisualFusion(d_sem, d_geo, config.d_model, len(config.cameras))
        self.lang_proj = nn.Linear(self.llm_embed_dim, config.d_model)  # W_l: X_l -> F_l
        self.proprio_proj = nn.Sequential(  # Proj_p
            nn.Linear(config.proprio_dim, config.d_model), nn.GELU(), nn.Linear(config.d_model, config.d_model)
        )
        for name, mean, std in (("sem", _SIGLIP_MEAN, _SIGLIP_STD), ("geo", _DINO_MEAN, _DINO_STD)):
            self.register_buffer(f"{name}_mean", torch.tensor(mean).view(1, 3, 1, 1), persistent=False)
            self.register_buffer(f"{name}_std", torch.tensor(std).view(1, 3, 1, 1), persistent=False)

    @staticmethod
    def _llm_dim(config: TriRelVLAConfig) -> int:
        return int(config.backbones["qwen3"]["hidden_size"])

    def encode_views(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """images: (B, V, 3, H, W) in [0, 1] -> F_sem (B, V, P, Ds), F_geo on the same grid (B, V, P, Dg)."""
        B, V = images.shape[:2]
        x = images.flatten(0, 1)  # (B*V, 3, H, W)
        g = self.config.grid_size
        frozen = not any(p.requires_grad for p in self.semantic_encoder.parameters())
        with torch.set_grad_enabled(torch.is_grad_enabled() and not frozen):
            f_sem, f_geo = self._run_encoders(x)
        gg = int(round(math.sqrt(f_geo.shape[1])))
        if gg != g:  # bring the geometric grid onto the semantic one
            m = f_geo.transpose(1, 2).reshape(B * V, -1, gg, gg)
            f_geo = F.interpolate(m, size=(g, g), mode="bilinear", align_corners=False).flatten(2).transpose(1, 2)
        return f_sem.reshape(B, V, g * g, -1), f_geo.reshape(B, V, g * g, -1)

    def _run_encoders(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        sem_in = self._resize(x, self.semantic_encoder.config.image_size)
        f_sem = self.semantic_encoder(pixel_values=(sem_in - self.sem_mean) / self.sem_std).last_hidden_state
        geo_in = self._resize(x, self.geometric_encoder.config.image_size)
        f_geo = self.geometric_encoder(pixel_values=(geo_in - self.geo_mean) / self.geo_std).last_hidden_state
        return f_sem, f_geo[:, 1:]  # drop DINOv2's CLS: (B*V, Pg, Dg)

    @staticmethod
    def _resize(x: torch.Tensor, size: int) -> torch.Tensor:
        if x.shape[-1] == size and x.shape[-2] == size:
            return x
        return F.interpolate(x, size=(size, size), mode="bilinear", align_corners=False)

    def forward(self, batch: dict[str, torch.Tensor], embed_tokens: nn.Module) -> dict[str, torch.Tensor]:
        """Returns F_v (B, N_v, d), pos (B, N_v, 3), X_l (B, L, D_llm), F_l (B, L, d), F_p (B, d)."""
        f_sem, f_geo = self.encode_views(batch["images"])
        pos = patch_centres_world(batch["depth"], batch["intrinsics"], batch["extrinsics"], self.config.grid_size)
        x_l = embed_tokens(batch["input_ids"])  # (B, L, D_llm)
        return {
            "F_v": self.fusion(f_sem, f_geo, pos),
            "pos": pos,
            "X_l": x_l,
            "F_l": self.lang_proj(x_l),
            "F_p": self.proprio_proj(batch["proprio_norm"]),
        }
