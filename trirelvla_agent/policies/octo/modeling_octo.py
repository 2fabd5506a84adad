"""Octo baseline (Octo Model Team: Ghosh, Walke, Pertsch, Black, Mees et al., 2024, "Octo: An Open-Source
Generalist Robot Policy", RSS 2024, arXiv:2405.12213), an implicit policy of the TriRelVLA paper's Table 1.

Kept: the token layout [task tokens || frame 1: observation tokens, readouts || frame 2: ...] with a
block-causal attention mask (task tokens see task tokens; observation tokens of frame t see the task and frames
<= t; readout tokens of frame t see the same but are seen by nothing, so they only read the sequence), a
convolutional patch stem per camera, learned position embeddings, and the diffusion action head: a
MLP-ResNet denoiser conditioned on the last frame's readout embedding predicts a chunk of actions, trained with
DDPM epsilon-prediction (cosine schedule, 20 steps) and sampled by DDPM.

Changed for the small scale: Octo-Small (12 layers, width 384) -> 2 layers, width 64; the frozen T5-base
language encoder -> a learned WordPiece embedding; 256 px / 16 px patches -> 128 px / 32 px; a proprioception
token per frame (optional in Octo); no goal-image tokens.
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.diffusion import NoiseSchedule, timestep_embedding
from trirelvla_agent.policies.common.encoders import TextEmbedding
from trirelvla_agent.policies.octo.configuration_octo import OctoConfig

TASK, OBS, READOUT = 0, 1, 2


def block_causal_mask(kinds: torch.Tensor, frames: torch.Tensor) -> torch.Tensor:
    """kinds, frames: (S,) token kind and frame index -> (S, S) bool, True where query i may NOT attend key j."""
    qk, kk = kinds[:, None], kinds[None, :]
    qf, kf = frames[:, None], frames[None, :]
    allowed = kk == TASK  # everyone reads the task
    allowed = allowed | ((qk != TASK) & (kk == OBS) & (kf <= qf))  # obs and readouts read past and present obs
    allowed = allowed | ((qk == READOUT) & (kk == READOUT) & (qf == kf) & torch.eye(len(kinds), dtype=torch.bool))
    return ~allowed


class PatchStem(nn.Module):
    """Octo's small conv stem + patchify: (N, 3, H, W) in [0, 1] -> (N, (H/p)^2, d)."""

    def __init__(self, d: int, patch: int) -> None:
        super().__init__()
        self.conv = nn.Sequential(nn.Conv2d(3, 32, 3, 2, 1), nn.GroupNorm(8, 32), nn.ReLU())
        self.patch = nn.Conv2d(32, d, patch // 2, patch // 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.patch(self.conv(x * 2.0 - 1.0)).flatten(2).transpose(1, 2)


class DiffusionHead(nn.Module):
    """eps(x_t, t | readout): (B, T*A), (B,), (B, d) -> (B, T*A); an MLP-ResNet as in Octo."""

    def __init__(self, d_in: int, d_cond: int, d: int, blocks: int, t_dim: int = 32) -> None:
        super().__init__()
        self.t_dim = t_dim
        self.t_mlp = nn.Sequential(nn.Linear(t_dim, 2 * t_dim), nn.Mish(), nn.Linear(2 * t_dim, t_dim))
        self.inp = nn.Linear(d_in + d_cond + t_dim, d)
        self.blocks = nn.ModuleList(
            nn.Sequential(nn.LayerNorm(d), nn.Linear(d, 4 * d), nn.Mish(), nn.Linear(4 * d, d)) for _ in range(blocks)
        )
        self.out = nn.Sequential(nn.Mish(), nn.Linear(d, d_in))

    def forward(self, x: torch.Tensor, t: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        h = self.inp(torch.cat([x, cond, self.t_mlp(timestep_embedding(t, self.t_dim))], dim=-1))
        for blk in self.blocks:
            h = h + blk(h)
        return self.out(h)


class OctoPolicy(BaselinePolicy):
    """Block-causal transformer over the observation window; readout -> diffusion head -> (B, T, A)."""

    config_class = OctoConfig

    def __init__(self, config: OctoConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        c, d = config, config.d_model
        self.text = TextEmbedding(int(c.backbones["qwen3"]["vocab_size"]), d)
        self.stems = nn.ModuleList(PatchStem(d, c.patch_size) for _ in c.cameras)
        self.proprio = nn.Linear(c.proprio_dim, d) if c.use_proprio else None
        self.readouts = nn.Parameter(torch.randn(c.n_readouts, d) * 0.02)
        n_patch = (c.image_size // c.patch_size) ** 2
        self.per_frame = len(c.cameras) * n_patch + int(c.use_proprio) + c.n_readouts
        S = c.max_text_len + c.obs_horizon * self.per_frame
        self.pos = nn.Parameter(torch.randn(S, d) * 0.02)
        kinds = [TASK] * c.max_text_len
        frames = [-1] * c.max_text_len
        for t in range(c.obs_horizon):
            kinds += [OBS] * (self.per_frame - c.n_readouts) + [READOUT] * c.n_readouts
            frames += [t] * self.per_frame
        self.register_buffer(
            "attn_mask", block_causal_mask(torch.tensor(kinds), torch.tensor(frames)), persistent=False
        )
        layer = nn.TransformerEncoderLayer(
            d, c.heads, 4 * d, dropout=0.0, activation="gelu", batch_first=True, norm_first=True
        )
        self.transformer = nn.TransformerEncoder(layer, c.layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(d)
        self.head = DiffusionHead(c.chunk_size * c.action_dim, d * c.n_readouts, c.head_dim, c.head_blocks)
        self.schedule = NoiseSchedule(c.diffusion_steps)

    def readout(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        """Last frame's readout embeddings, flattened: (B, n_readouts * d)."""
        c = self.config
        images = b["images"]  # (B, To, V, 3, H, W)
        B, To = images.shape[:2]
        frames = []
        for t in range(To):
            toks = [stem(images[:, t, v].contiguous()) for v, stem in enumerate(self.stems)]  # V x (B, P, d)
            if self.proprio is not None:
                toks.append(self.proprio(b["proprio_norm"][:, t]).unsqueeze(1))  # (B, 1, d)
            toks.append(self.readouts.unsqueeze(0).expand(B, -1, -1))  # (B, R, d)
            frames.append(torch.cat(toks, dim=1))
        x = torch.cat([self.text(b["input_ids"]), *frames], dim=1) + self.pos  # (B, S, d)
        pad = torch.cat([b["attention_mask"] == 0, x.new_zeros(B, To * self.per_frame, dtype=torch.bool)], dim=1)
        h = self.norm(self.transformer(x, mask=self.attn_mask, src_key_padding_mask=pad))
        return h[:, -c.n_readouts :].flatten(1)

    def compute_loss(
        self, b: dict[str, torch.Tensor], generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """DDPM epsilon MSE; noise from `generator`, else torch's global RNG (seeded and checkpointed by the trainer)."""
        x0 = b["actions"].flatten(1)  # (B, T*A)
        noise = torch.randn(x0.shape, generator=generator, device=x0.device)
        t = self.schedule.sample_timesteps(x0.shape[0], x0.device, generator)
        eps = self.head(self.schedule.add_noise(x0, noise, t), t, self.readout(b))
        err = F.mse_loss(eps, noise, reduction="none").view_as(b["actions"])  # (B, T, A)
        if "action_is_pad" in b:
            keep = (~b["action_is_pad"]).unsqueeze(-1).to(err.dtype)
            loss = (err * keep).sum() / (keep.sum() * err.shape[-1]).clamp_min(1.0)
        else:
            loss = err.mean()
        return loss, {"loss_mse": float(loss.detach())}

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        cond = self.readout(b)
        B, c = cond.shape[0], self.config
        x = self.schedule.ddpm_sample(
            lambda x, t: self.head(x, t, cond),
            (B, c.chunk_size * c.action_dim),
            self.noise_generator(cond.device),
            cond.device,
        )
        return x.view(B, c.chunk_size, c.action_dim)
