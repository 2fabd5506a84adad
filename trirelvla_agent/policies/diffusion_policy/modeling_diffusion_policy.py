"""Diffusion Policy baseline (Chi, Feng, Du, Xu, Cousineau, Burchfiel & Song, 2023, "Diffusion Policy:
Visuomotor Policy Learning via Action Diffusion", RSS 2023, arXiv:2303.04137), an implicit policy of Table 1.

Kept: the CNN-based variant: one image encoder per camera (ResNet-style with GroupNorm and spatial-softmax
keypoints) over To observation frames, with the proprioception, forms the global condition; a 1D temporal U-Net
denoiser whose residual blocks are FiLM-modulated by [diffusion-step embedding || condition]
(`unet1d.ConditionalUnet1D`); DDPM training with the squared-cosine schedule, epsilon prediction and an MSE loss;
DDIM sampling (10 steps) at inference with x0 clipping; receding horizon (predict Tp actions, execute Ta);
an EMA copy of the networks (power warm-up 0.75) used for acting.

Changed for the small scale and for this benchmark: ResNet-18 -> a 2-block ResNet, U-Net widths (256, 512, 1024)
-> (32, 64, 128), no random-crop augmentation; a learned mean-pooled WordPiece embedding of the instruction is
added to the global condition (the original is single-task); the prediction horizon starts at the current frame
(the original's Tp starts To-1 frames back); the EMA is updated at the start of each training forward, so it
lags one step.
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.diffusion import EMA, NoiseSchedule
from trirelvla_agent.policies.common.encoders import TextEmbedding, masked_mean
from trirelvla_agent.policies.diffusion_policy.configuration_diffusion_policy import DiffusionConfig
from trirelvla_agent.policies.diffusion_policy.unet1d import ConditionalUnet1D, ImageEncoder


class DiffusionNets(nn.Module):
    """Everything with weights that the EMA averages: observation encoders and the denoiser."""

    def __init__(self, config: DiffusionConfig) -> None:
        super().__init__()
        c = config
        self.image_encoders = nn.ModuleList(
            ImageEncoder(c.vision_channels, c.keypoints, c.vision_dim) for _ in c.cameras
        )
        self.text = TextEmbedding(int(c.backbones["qwen3"]["vocab_size"]), c.lang_dim)
        cond_dim = c.obs_horizon * (len(c.cameras) * c.vision_dim + c.proprio_dim) + c.lang_dim
        self.unet = ConditionalUnet1D(c.action_dim, cond_dim, c.down_dims, c.kernel_size, c.n_groups, c.step_embed_dim)

    def condition(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        """Global condition (B, To * (V * F + P) + d_lang)."""
        images = b["images"]  # (B, To, V, 3, H, W)
        B, To = images.shape[:2]
        feats = [  # contiguous: conv backward segfaulted on the strided slice (torch 2.13 CPU)
            enc(images[:, :, v].flatten(0, 1).contiguous()).reshape(B, To, -1)
            for v, enc in enumerate(self.image_encoders)
        ]
        obs = torch.cat([*feats, b["proprio_norm"]], dim=-1).flatten(1)  # (B, To * (V*F + P))
        lang = masked_mean(self.text(b["input_ids"]), b["attention_mask"])  # (B, d_lang)
        return torch.cat([obs, lang], dim=-1)


class DiffusionPolicy(BaselinePolicy):
    """Observation -> condition -> DDIM-denoised action horizon (B, Tp, A)."""

    config_class = DiffusionConfig

    def __init__(self, config: DiffusionConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.nets = DiffusionNets(config)
        self.schedule = NoiseSchedule(config.num_train_timesteps)
        self.ema = EMA(self.nets, config.ema_power, config.ema_max_decay) if config.use_ema else None

    def compute_loss(
        self, b: dict[str, torch.Tensor], generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """DDPM epsilon-prediction MSE. Noise and steps come from `generator`, else torch's global RNG, which
        the trainer seeds and checkpoints (so that resuming is exact)."""
        if self.ema is not None and self.training and torch.is_grad_enabled():
            self.ema.update(self.nets)  # the weights after the previous optimizer step
        x0 = b["actions"]  # (B, Tp, A) normalised
        B = x0.shape[0]
        noise = torch.randn(x0.shape, generator=generator, device=x0.device)
        t = self.schedule.sample_timesteps(B, x0.device, generator)
        eps = self.nets.unet(self.schedule.add_noise(x0, noise, t), t, self.nets.condition(b))
        err = F.mse_loss(eps, noise, reduction="none")  # (B, Tp, A)
        if "action_is_pad" in b:
            keep = (~b["action_is_pad"]).unsqueeze(-1).to(err.dtype)
            loss = (err * keep).sum() / (keep.sum() * err.shape[-1]).clamp_min(1.0)
        else:
            loss = err.mean()
        return loss, {"loss_mse": float(loss.detach())}

    def acting_nets(self) -> DiffusionNets:
        return self.ema.model if self.ema is not None and not self.training else self.nets

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        nets, cfg = self.acting_nets(), self.config
        cond = nets.condition(b)
        device = cond.device
        shape = (cond.shape[0], cfg.chunk_size, cfg.action_dim)
        return self.schedule.ddim_sample(
            lambda x, t: nets.unet(x, t, cond), shape, cfg.num_inference_steps, self.noise_generator(device), device
        )
