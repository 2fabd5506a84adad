"""SpatialVLA baseline (Qu, Song, Chen et al., 2025, "SpatialVLA: Exploring Spatial Representations for
Visual-Language-Action Model", arXiv:2501.15830), an implicit VLA with 3D-aware inputs and outputs.

Kept: (1) Ego3D position encoding (`ego3d`): each SigLIP patch token of every view gets the encoding (sin/cos +
MLP) of its 3D position in the egocentric camera frame, back-projected from the depth image and the camera
intrinsics, added to its features before the projector; no extrinsics are used, so the policy needs no
robot-camera calibration. (2) Adaptive action grids (`grids.ActionGrid`): each action dimension is discretised
into cells of equal probability under a Gaussian fitted to the training actions (fitted in `set_normalization`,
saved as buffers with the weights); each action of the chunk becomes one token per dimension, predicted
autoregressively by the LLM after [instruction || visual tokens] with cross-entropy (teacher forcing) and decoded
greedily to the cell centres.

Changed for the small scale and this benchmark: PaliGemma-2 -> tiny random SigLIP + Qwen3 (`*_path` loads real
ones); the depth comes from the simulator's depth camera (SpatialVLA estimates it with ZoeDepth); one grid per
dimension (SpatialVLA: a polar grid over translation and a grid over rotation, 3 tokens per action) with two
gripper cells; the action-token embeddings are a separate table tied to the output head (SpatialVLA adds the grid
tokens to the vocabulary); no spatial embedding adaptation.
"""

from __future__ import annotations

from typing import Any, ClassVar

import torch
import torch.nn.functional as F
from torch import nn

from trirelvla_agent.policies.common.backbones import build_qwen3
from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.encoders import PatchEncoder
from trirelvla_agent.policies.common.heads import Projector
from trirelvla_agent.policies.common.llm import causal_allowed, positions, run_llm
from trirelvla_agent.policies.spatialvla.configuration_spatialvla import SpatialVLAConfig
from trirelvla_agent.policies.spatialvla.ego3d import Ego3DEncoding, ego3d_positions
from trirelvla_agent.policies.spatialvla.grids import ActionGrid
from trirelvla_agent.policies.spatialvla.processor_spatialvla import SpatialVLAProcessor


class SpatialVLAPolicy(BaselinePolicy):
    """[instruction || Ego3D-encoded patches] -> Qwen3 -> chunk_size x action_dim grid tokens."""

    config_class = SpatialVLAConfig
    processor_class: ClassVar[type[SpatialVLAProcessor]] = SpatialVLAProcessor
    obs_mode: ClassVar[str] = "rgbd"

    def __init__(self, config: SpatialVLAConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.encoder = PatchEncoder(config, use_dinov2=False)
        self.ego3d = Ego3DEncoding(self.encoder.out_dim, config.pe_freqs)
        self.llm = build_qwen3(config.backbones["qwen3"], config.qwen3_path)
        D = self.llm.config.hidden_size
        self.projector = Projector(self.encoder.out_dim, D)
        self.grid = ActionGrid(config.action_dim, config.n_bins)
        self.action_embed = nn.Embedding(config.action_dim * config.n_bins, D)
        nn.init.normal_(self.action_embed.weight, std=D**-0.5)

    def set_normalization(self, stats: dict) -> None:
        """The action / proprio normalisation, then the action grids fitted to the action statistics."""
        super().set_normalization(stats)
        self.grid.fit(stats["actions"], self.normalizer)

    # ---- model ----
    def prefix(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """[instruction || visual tokens] embeddings (B, L + Nv, D) and their validity."""
        feats = self.encoder(b["images"][:, -1])  # (B, V*P, Ds)
        pos = ego3d_positions(b["depth"], b["intrinsics"], self.encoder.grid, self.config.max_depth)
        vis = self.projector(feats + self.ego3d(pos))  # (B, V*P, D)
        text = self.llm.get_input_embeddings()(b["input_ids"])
        valid = torch.cat([b["attention_mask"], b["attention_mask"].new_ones(vis.shape[:2])], dim=1)
        return torch.cat([text, vis], dim=1), valid

    def action_logits(self, prefix: torch.Tensor, valid: torch.Tensor, ids: torch.Tensor) -> torch.Tensor:
        """Logits (B, k + 1, n_bins) of action tokens 0..k given the first k cell ids (B, k); token j is dimension
        j % action_dim of chunk step j // action_dim."""
        A, n = self.config.action_dim, self.config.n_bins
        k = ids.shape[1]
        dims = torch.arange(k + 1, device=ids.device) % A  # dimension of each predicted token
        h = torch.cat([prefix, self.action_embed(dims[:k] * n + ids)], dim=1)
        valid = torch.cat([valid, valid.new_ones(valid.shape[0], k)], dim=1)
        states = run_llm(self.llm, h, causal_allowed(valid), positions(valid))[:, prefix.shape[1] - 1 :]
        table = self.action_embed.weight.view(A, n, -1)[dims]  # (k + 1, n, D): tied head of each token's grid
        return torch.einsum("bkd,knd->bkn", states, table)

    def compute_loss(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        target = self.grid.encode(b["actions"]).flatten(1)  # (B, T*A)
        prefix, valid = self.prefix(b)
        logits = self.action_logits(prefix, valid, target[:, :-1])  # (B, T*A, n_bins)
        ce = F.cross_entropy(logits.flatten(0, 1), target.flatten(), reduction="none").view_as(target)
        keep = torch.ones_like(ce)
        if "action_is_pad" in b:
            keep = (~b["action_is_pad"].bool()).repeat_interleave(self.config.action_dim, dim=1).to(ce.dtype)
        loss = (ce * keep).sum() / keep.sum().clamp_min(1.0)
        acc = ((logits.argmax(-1) == target).to(ce.dtype) * keep).sum() / keep.sum().clamp_min(1.0)
        return loss, {"loss_ce": float(loss.detach()), "token_acc": float(acc)}

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        T, A = self.config.chunk_size, self.config.action_dim
        prefix, valid = self.prefix(b)
        ids = torch.zeros(prefix.shape[0], 0, dtype=torch.long, device=prefix.device)
        for _ in range(T * A):  # greedy autoregressive decoding
            nxt = self.action_logits(prefix, valid, ids)[:, -1].argmax(-1, keepdim=True)
            ids = torch.cat([ids, nxt], dim=1)
        return self.grid.decode(ids.view(-1, T, A))  # (B, T, A) cell centres, normalised
