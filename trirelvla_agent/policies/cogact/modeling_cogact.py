"""CogACT baseline (Li, Zhang, Wang et al., 2024, "CogACT: A Foundational Vision-Language-Action Model for
Synergizing Cognition and Action in Robotic Manipulation", arXiv:2411.19650), an implicit VLA.

Kept: the split into a VLM and a separate action module. The VLM (Prismatic-style SigLIP + DINOv2 patch tokens
of every view -> MLP projector -> causal LLM after the instruction) gets one learned cognition token appended at
the end of its input; its last-layer output state, the cognition feature, is all that the action module sees.
The action module is a diffusion transformer (`dit.ActionDiT`) that denoises the whole chunk (current action and
the next ones), conditioned through adaLN-Zero on the diffusion-step embedding plus the cognition feature (which
is also its first token); DDPM training with epsilon prediction and MSE, the loss repeated over several noise
draws per VLM pass; classifier-free guidance: in training the cognition feature is replaced by a learned null
condition with probability `cond_drop_prob`, at inference eps = eps_null + cfg_scale * (eps_cog - eps_null) over
DDIM steps; adaptive action ensembling (`ensemble.AdaptiveEnsembler`) of the chunks predicted every
`n_action_steps` steps.

Changed for the small scale: Llama-2-7B and the Prismatic encoders -> tiny random Qwen3 / SigLIP / DINOv2
(`*_path` loads real ones); DiT-Base -> 2 blocks of width 64; a chunk of 8 actions (CogACT: 16); both views are
encoded (CogACT uses the third-person one); the squared-cosine schedule (CogACT: linear).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from trirelvla_agent.policies.cogact.configuration_cogact import CogACTConfig
from trirelvla_agent.policies.cogact.dit import ActionDiT
from trirelvla_agent.policies.cogact.ensemble import AdaptiveEnsembler
from trirelvla_agent.policies.common.backbones import build_qwen3
from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.diffusion import NoiseSchedule
from trirelvla_agent.policies.common.encoders import PatchEncoder
from trirelvla_agent.policies.common.heads import Projector
from trirelvla_agent.policies.common.llm import causal_allowed, positions, run_llm


class CogACTPolicy(BaselinePolicy):
    """[instruction || visual tokens || cognition token] -> Qwen3 -> cognition feature -> DiT -> (B, T, A)."""

    config_class = CogACTConfig

    def __init__(self, config: CogACTConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.encoder = PatchEncoder(config, use_dinov2=True)
        self.llm = build_qwen3(config.backbones["qwen3"], config.qwen3_path)
        D = self.llm.config.hidden_size
        self.projector = Projector(self.encoder.out_dim, D)
        self.cognition_token = nn.Parameter(torch.randn(1, D) * D**-0.5)
        self.null_condition = nn.Parameter(torch.randn(D) * 0.02)
        c = config
        self.dit = ActionDiT(c.action_dim, c.chunk_size, D, c.dit_dim, c.dit_layers, c.dit_heads)
        self.schedule = NoiseSchedule(c.num_train_timesteps)
        self.ensembler = AdaptiveEnsembler(c.ensemble_alpha)
        self._step = 0

    def cognition(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        """The cognition feature (B, D): the last-layer state of the cognition token."""
        vis = self.projector(self.encoder(b["images"][:, -1]))  # (B, V*P, D)
        text = self.llm.get_input_embeddings()(b["input_ids"])  # (B, L, D)
        B = text.shape[0]
        h = torch.cat([text, vis, self.cognition_token.unsqueeze(0).expand(B, -1, -1)], dim=1)
        valid = torch.cat([b["attention_mask"], b["attention_mask"].new_ones(B, vis.shape[1] + 1)], dim=1)
        return run_llm(self.llm, h, causal_allowed(valid), positions(valid))[:, -1]

    def compute_loss(
        self, b: dict[str, torch.Tensor], generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """Epsilon MSE over `repeated_diffusion_steps` noise draws per window, the condition dropped at random
        in training; noise from `generator`, else torch's global RNG (seeded and checkpointed by the trainer)."""
        r = self.config.repeated_diffusion_steps
        cog = self.cognition(b).repeat_interleave(r, dim=0)  # (B*r, D)
        x0 = b["actions"].repeat_interleave(r, dim=0)  # (B*r, T, A)
        n, device = x0.shape[0], x0.device
        if self.training and self.config.cond_drop_prob > 0:
            drop = torch.rand(n, generator=generator, device=device) < self.config.cond_drop_prob
            cog = torch.where(drop.unsqueeze(-1), self.null_condition.expand_as(cog), cog)
        noise = torch.randn(x0.shape, generator=generator, device=device)
        t = self.schedule.sample_timesteps(n, device, generator)
        eps = self.dit(self.schedule.add_noise(x0, noise, t), t, cog)
        err = F.mse_loss(eps, noise, reduction="none")  # (B*r, T, A)
        if "action_is_pad" in b:
            keep = (~b["action_is_pad"].bool()).repeat_interleave(r, dim=0).unsqueeze(-1).to(err.dtype)
            loss = (err * keep).sum() / (keep.sum() * err.shape[-1]).clamp_min(1.0)
        else:
            loss = err.mean()
        return loss, {"loss_mse": float(loss.detach())}

    def guided_eps(self, x: torch.Tensor, t: torch.Tensor, cog: torch.Tensor, scale: float) -> torch.Tensor:
        """Classifier-free guidance: eps_null + scale * (eps_cog - eps_null) (scale 1: the conditional one)."""
        if scale == 1.0:
            return self.dit(x, t, cog)
        both = self.dit(torch.cat([x, x]), torch.cat([t, t]), torch.cat([cog, self.null_condition.expand_as(cog)]))
        e_cog, e_null = both.chunk(2)
        return e_null + scale * (e_cog - e_null)

    def sample_actions(self, b: dict[str, torch.Tensor], cfg_scale: float | None = None) -> torch.Tensor:
        c = self.config
        cog = self.cognition(b)
        scale = c.cfg_scale if cfg_scale is None else float(cfg_scale)
        device = cog.device
        return self.schedule.ddim_sample(
            lambda x, t: self.guided_eps(x, t, cog, scale),
            (cog.shape[0], c.chunk_size, c.action_dim),
            c.num_inference_steps,
            self.noise_generator(device),
            device,
        )

    # ---- acting with adaptive ensembling ----
    def reset(self) -> None:
        """Start of an episode: drop queued actions, the history and the ensembled chunks."""
        super().reset()
        self.ensembler.reset()
        self._step = 0

    @torch.no_grad()
    def select_action(self, obs: dict[str, Any]) -> np.ndarray:
        """One env observation -> one action (7,). With `adaptive_ensemble`, a chunk is predicted every
        `n_action_steps` steps and the step's action ensembles every chunk that covers it; else the chunk queue."""
        if not self.config.adaptive_ensemble:
            return super().select_action(obs)
        if self.config.obs_horizon > 1 and bool(self.trained_with_history):
            obs = self._with_history(obs)
        if self._step % self.config.n_action_steps == 0:
            chunk = self.predict_action_chunk(obs, batched=False)[0]
            self.ensembler.add(self._step, chunk.float().cpu().numpy())
        action = self.ensembler.action(self._step)
        self._step += 1
        return np.clip(action, -1.0, 1.0).astype(np.float32)
