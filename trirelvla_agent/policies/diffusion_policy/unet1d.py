"""The networks of Diffusion Policy (Chi et al., 2023), after the authors' `ConditionalUnet1D` and
`MultiImageObsEncoder`: a 1D temporal U-Net whose residual blocks are FiLM-conditioned on the diffusion step and
the observation, and a per-camera convolutional encoder with GroupNorm and spatial-softmax keypoints.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from trirelvla_agent.policies.common.diffusion import timestep_embedding


class Conv1dBlock(nn.Module):
    """Conv1d -> GroupNorm -> Mish: (B, C_in, T) -> (B, C_out, T)."""

    def __init__(self, c_in: int, c_out: int, k: int, groups: int) -> None:
        super().__init__()
        self.block = nn.Sequential(nn.Conv1d(c_in, c_out, k, padding=k // 2), nn.GroupNorm(groups, c_out), nn.Mish())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.block(x)


class ConditionalResidualBlock1D(nn.Module):
    """Two conv blocks with FiLM in between: out = conv2(scale(c) * conv1(x) + bias(c)) + residual(x)."""

    def __init__(self, c_in: int, c_out: int, cond_dim: int, k: int, groups: int) -> None:
        super().__init__()
        self.blocks = nn.ModuleList([Conv1dBlock(c_in, c_out, k, groups), Conv1dBlock(c_out, c_out, k, groups)])
        self.cond_encoder = nn.Sequential(nn.Mish(), nn.Linear(cond_dim, 2 * c_out))
        self.residual = nn.Conv1d(c_in, c_out, 1) if c_in != c_out else nn.Identity()

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        out = self.blocks[0](x)  # (B, C_out, T)
        scale, bias = self.cond_encoder(cond).unsqueeze(-1).chunk(2, dim=1)  # (B, C_out, 1) each
        out = self.blocks[1](scale * out + bias)
        return out + self.residual(x)


class ConditionalUnet1D(nn.Module):
    """eps_theta(a_t, t, c): noisy actions (B, T, A), steps (B,), global condition (B, C) -> noise (B, T, A)."""

    def __init__(
        self, action_dim: int, cond_dim: int, down_dims: tuple[int, ...], k: int, groups: int, step_dim: int
    ) -> None:
        super().__init__()
        self.step_dim = step_dim
        self.step_encoder = nn.Sequential(
            nn.Linear(step_dim, 4 * step_dim), nn.Mish(), nn.Linear(4 * step_dim, step_dim)
        )
        c = cond_dim + step_dim
        dims = [action_dim, *down_dims]
        pairs = list(zip(dims[:-1], dims[1:]))
        self.down = nn.ModuleList()
        for i, (ci, co) in enumerate(pairs):
            last = i == len(pairs) - 1
            self.down.append(nn.ModuleList([
                ConditionalResidualBlock1D(ci, co, c, k, groups), ConditionalResidualBlock1D(co, co, c, k, groups),
                nn.Conv1d(co, co, 3, 2, 1) if not last else nn.Identity(),
            ]))  # fmt: skip
        mid = down_dims[-1]
        self.mid = nn.ModuleList([ConditionalResidualBlock1D(mid, mid, c, k, groups) for _ in range(2)])
        self.up = nn.ModuleList()
        for ci, co in reversed(pairs[1:]):  # each level upsamples; the first level's skip is unused (as upstream)
            self.up.append(nn.ModuleList([
                ConditionalResidualBlock1D(co * 2, ci, c, k, groups), ConditionalResidualBlock1D(ci, ci, c, k, groups),
                nn.ConvTranspose1d(ci, ci, 4, 2, 1),
            ]))  # fmt: skip
        self.final = nn.Sequential(
            Conv1dBlock(down_dims[0], down_dims[0], k, groups), nn.Conv1d(down_dims[0], action_dim, 1)
        )

    def forward(self, x: torch.Tensor, t: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        c = torch.cat([self.step_encoder(timestep_embedding(t, self.step_dim)), cond], dim=-1)  # (B, C + S)
        h = x.transpose(1, 2)  # (B, A, T)
        skips = []
        for res1, res2, down in self.down:
            h = res2(res1(h, c), c)
            skips.append(h)
            h = down(h)
        for blk in self.mid:
            h = blk(h, c)
        for res1, res2, up in self.up:
            h = res2(res1(torch.cat([h, skips.pop()], dim=1), c), c)
            h = up(h)
        return self.final(h).transpose(1, 2)  # (B, T, A)


class SpatialSoftmax(nn.Module):
    """Feature maps (N, C, H, W) -> expected (x, y) of `k` learned keypoint maps (N, 2k) (Levine et al. 2016)."""

    def __init__(self, c: int, k: int) -> None:
        super().__init__()
        self.kp = nn.Conv2d(c, k, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        f = self.kp(x)  # (N, k, H, W)
        N, k, H, W = f.shape
        p = F.softmax(f.flatten(2), dim=-1)  # (N, k, H*W)
        ys, xs = torch.meshgrid(
            torch.linspace(-1, 1, H, device=x.device), torch.linspace(-1, 1, W, device=x.device), indexing="ij"
        )
        grid = torch.stack([xs.flatten(), ys.flatten()], dim=-1)  # (H*W, 2)
        return (p @ grid).flatten(1)  # (N, 2k)


class _ResBlock(nn.Module):
    def __init__(self, c_in: int, c_out: int, groups: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(c_in, c_out, 3, 2, 1)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, 1, 1)
        self.n1, self.n2 = nn.GroupNorm(groups, c_out), nn.GroupNorm(groups, c_out)
        self.skip = nn.Conv2d(c_in, c_out, 1, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = F.relu(self.n1(self.conv1(x)))
        return F.relu(self.n2(self.conv2(h)) + self.skip(x))


class ImageEncoder(nn.Module):
    """A small ResNet (GroupNorm instead of BatchNorm, as Diffusion Policy does) + spatial softmax:
    (N, 3, H, W) in [0, 1] -> (N, out_dim)."""

    def __init__(self, c: int, k: int, out_dim: int) -> None:
        super().__init__()
        g = max(1, c // 4)
        self.stem = nn.Sequential(nn.Conv2d(3, c, 5, 2, 2), nn.GroupNorm(g, c), nn.ReLU())
        self.blocks = nn.Sequential(_ResBlock(c, 2 * c, g), _ResBlock(2 * c, 2 * c, g))
        self.pool = SpatialSoftmax(2 * c, k)
        self.out = nn.Linear(2 * k, out_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.pool(self.blocks(self.stem(x * 2.0 - 1.0))))
