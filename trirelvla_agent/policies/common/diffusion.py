"""Diffusion pieces shared by Diffusion Policy and Octo's action head.

- `NoiseSchedule`: DDPM (Ho et al. 2020) forward process with the squared-cosine schedule (Nichol & Dhariwal
  2021, diffusers' `squaredcos_cap_v2`, Diffusion Policy's choice), epsilon prediction, DDPM ancestral
  sampling (Octo) and deterministic DDIM sampling (Song et al. 2021; Diffusion Policy's fast inference), both
  clipping the predicted x0 to [-1, 1] (the normalised action range). Every draw takes an explicit generator.
- `timestep_embedding`: sinusoidal embedding of the diffusion step.
- `EMA`: the power-schedule weight average of Diffusion Policy (`EMAModel`: decay 1 - (1 + step)^-0.75,
  capped at `max_decay`), over a copy of a module kept in the state dict.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable

import torch
from torch import nn


def timestep_embedding(t: torch.Tensor, dim: int) -> torch.Tensor:
    """t: (B,) diffusion steps -> (B, dim) sin/cos features."""
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, device=t.device, dtype=torch.float32) / max(half - 1, 1))
    ang = t.float()[:, None] * freqs[None]
    return torch.cat([ang.sin(), ang.cos()], dim=-1)


class NoiseSchedule(nn.Module):
    """Squared-cosine DDPM schedule over `num_train_steps` steps (buffers not saved: they follow the config)."""

    def __init__(self, num_train_steps: int) -> None:
        super().__init__()
        self.num_train_steps = num_train_steps
        f = lambda t: math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2
        betas = [min(1 - f((i + 1) / num_train_steps) / f(i / num_train_steps), 0.999) for i in range(num_train_steps)]
        betas_t = torch.tensor(betas, dtype=torch.float32)
        self.register_buffer("betas", betas_t, persistent=False)
        self.register_buffer("alphas_cumprod", torch.cumprod(1.0 - betas_t, 0), persistent=False)

    def sample_timesteps(self, n: int, device: torch.device, generator: torch.Generator | None) -> torch.Tensor:
        return torch.randint(0, self.num_train_steps, (n,), device=device, generator=generator)

    def add_noise(self, x0: torch.Tensor, noise: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """q(x_t | x_0): x0, noise (B, ...), t (B,)."""
        ac = self.alphas_cumprod[t].view(-1, *([1] * (x0.dim() - 1)))
        return ac.sqrt() * x0 + (1 - ac).sqrt() * noise

    def _x0(self, x: torch.Tensor, eps: torch.Tensor, ac: torch.Tensor) -> torch.Tensor:
        return ((x - (1 - ac).sqrt() * eps) / ac.sqrt()).clamp(-1.0, 1.0)

    @torch.no_grad()
    def ddim_sample(
        self, eps_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], shape: tuple[int, ...], steps: int,
        generator: torch.Generator, device: torch.device,
    ) -> torch.Tensor:  # fmt: skip
        """Deterministic DDIM (eta = 0) from x_T ~ N(0, I) in `steps` steps; eps_fn(x_t (B, ...), t (B,))."""
        x = torch.randn(shape, generator=generator, device=device)
        ratio = self.num_train_steps // steps
        ts = (torch.arange(steps, device=device) * ratio).flip(0)  # e.g. 90, 80, ..., 0
        for t in ts.tolist():
            tt = torch.full((shape[0],), t, device=device, dtype=torch.long)
            eps = eps_fn(x, tt)
            ac = self.alphas_cumprod[t]
            ac_prev = self.alphas_cumprod[t - ratio] if t - ratio >= 0 else torch.ones((), device=device)
            x0 = self._x0(x, eps, ac)
            eps = (x - ac.sqrt() * x0) / (1 - ac).sqrt()  # consistent with the clipped x0
            x = ac_prev.sqrt() * x0 + (1 - ac_prev).sqrt() * eps
        return x

    @torch.no_grad()
    def ddpm_sample(
        self, eps_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], shape: tuple[int, ...],
        generator: torch.Generator, device: torch.device,
    ) -> torch.Tensor:  # fmt: skip
        """Ancestral DDPM sampling over every training step, posterior variance beta~_t."""
        x = torch.randn(shape, generator=generator, device=device)
        for t in range(self.num_train_steps - 1, -1, -1):
            tt = torch.full((shape[0],), t, device=device, dtype=torch.long)
            ac = self.alphas_cumprod[t]
            ac_prev = self.alphas_cumprod[t - 1] if t > 0 else torch.ones((), device=device)
            beta = self.betas[t]
            x0 = self._x0(x, eps_fn(x, tt), ac)
            mean = (ac_prev.sqrt() * beta / (1 - ac)) * x0 + ((1 - beta).sqrt() * (1 - ac_prev) / (1 - ac)) * x
            if t > 0:
                var = beta * (1 - ac_prev) / (1 - ac)
                mean = mean + var.sqrt() * torch.randn(shape, generator=generator, device=device)
            x = mean
        return x


class EMA(nn.Module):
    """Exponential moving average of `source`'s parameters in a frozen copy (`.model`), saved with the policy."""

    def __init__(self, source: nn.Module, power: float = 0.75, max_decay: float = 0.9999) -> None:
        super().__init__()
        self.model = copy.deepcopy(source).requires_grad_(False)
        self.power, self.max_decay = power, max_decay
        self.register_buffer("step", torch.zeros((), dtype=torch.long))

    def decay(self) -> float:
        return min(self.max_decay, max(0.0, 1.0 - (1.0 + float(self.step)) ** -self.power))

    @torch.no_grad()
    def update(self, source: nn.Module) -> None:
        d = self.decay()
        for e, p in zip(self.model.parameters(), source.parameters()):
            e.lerp_(p.detach(), 1.0 - d)
        for e, b in zip(self.model.buffers(), source.buffers()):
            e.copy_(b)
        self.step += 1
