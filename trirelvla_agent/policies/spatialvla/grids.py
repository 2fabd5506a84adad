"""SpatialVLA's adaptive action grids: each action dimension is cut into cells of equal probability under a
Gaussian fitted to the training actions, so that the grid is fine where the data is dense and coarse in its tails.

Here each of the six arm dimensions gets its own grid of `n_bins` cells over the normalised range [-1, 1] (the
mean and std of the data, normalised with the q01/q99 of `Normalizer`); the gripper gets two cells (open / close,
as SpatialVLA's gripper tokens): it is encoded to the first or last id and any id decodes to exactly -1 or +1
(the lower half of the ids to -1). The edges and centres are buffers of the checkpoint.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import nn

from trirelvla_agent.policies.common.processor import GRIPPER_INDEX


class ActionGrid(nn.Module):
    """Per-dimension cells: `encode` (..., A) in [-1, 1] -> cell ids (..., A); `decode` -> cell centres."""

    def __init__(self, action_dim: int, n_bins: int) -> None:
        super().__init__()
        self.action_dim, self.n_bins = action_dim, n_bins
        self.register_buffer("edges", torch.zeros(action_dim, n_bins - 1))
        self.register_buffer("centres", torch.zeros(action_dim, n_bins))
        self.register_buffer("fitted", torch.tensor(False))
        """True once `fit` has set the grids from data statistics (else: uniform cells)."""
        self._set(torch.zeros(action_dim), torch.zeros(action_dim))

    def _set(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        n = self.n_bins
        p = torch.arange(1, n, dtype=torch.float64) / n
        uniform = torch.linspace(-1.0, 1.0, n + 1, dtype=torch.float64)[1:-1]
        edges = torch.empty(self.action_dim, n - 1, dtype=torch.float64)
        for d in range(self.action_dim):
            if std[d] > 1e-4:
                e = (float(mean[d]) + float(std[d]) * torch.special.ndtri(p)).clamp(-1.0, 1.0)
                e = torch.maximum(e, torch.cummax(e, 0).values)  # monotone after clipping
                edges[d] = e
            else:  # a constant dimension: uniform cells
                edges[d] = uniform
        bounds = torch.cat(
            [
                -torch.ones(self.action_dim, 1, dtype=torch.float64),
                edges,
                torch.ones(self.action_dim, 1, dtype=torch.float64),
            ],
            1,
        )
        centres = (bounds[:, :-1] + bounds[:, 1:]) / 2
        if GRIPPER_INDEX < self.action_dim:  # two cells: open (-1) / close (+1)
            edges[GRIPPER_INDEX] = 0.0
            centres[GRIPPER_INDEX, : n // 2], centres[GRIPPER_INDEX, n // 2 :] = -1.0, 1.0
        with torch.no_grad():
            self.edges.copy_(edges.float())
            self.centres.copy_(centres.float())

    def fit(self, stats: Mapping[str, Any], normalizer: nn.Module) -> None:
        """Fit the cells to the action statistics of the dataset reader (`mean`, `std`, `q01`, `q99`)."""
        missing = [k for k in ("mean", "std", "q01", "q99") if k not in stats]
        if missing:
            raise ValueError(f"action statistics lack {missing}: the adaptive action grids are fitted to mean and std")
        mean = torch.as_tensor(np.asarray(stats["mean"]), dtype=torch.float32)
        std = torch.as_tensor(np.asarray(stats["std"]), dtype=torch.float32)
        if mean.shape != (self.action_dim,) or std.shape != (self.action_dim,):
            raise ValueError(f"action mean {tuple(mean.shape)} / std {tuple(std.shape)}: expected ({self.action_dim},)")
        lo, hi = normalizer.action_q01.cpu(), normalizer.action_q99.cpu()
        span = (hi - lo).clamp_min(1e-6)
        self._set(2.0 * (mean - lo) / span - 1.0, 2.0 * std / span)  # the statistics in normalised units
        self.fitted.fill_(True)

    def encode(self, a: torch.Tensor) -> torch.Tensor:
        """Normalised actions (..., A) -> cell ids (..., A) in [0, n_bins)."""
        flat = a.clamp(-1.0, 1.0).reshape(-1, self.action_dim).T.contiguous()  # (A, N)
        ids = torch.searchsorted(self.edges, flat, right=False)  # value == edge goes to the lower cell
        return ids.T.reshape(a.shape)

    def decode(self, ids: torch.Tensor) -> torch.Tensor:
        """Cell ids (..., A) -> cell centres (..., A)."""
        dims = torch.arange(self.action_dim, device=ids.device).expand_as(ids)
        return self.centres[dims, ids]

    def widths(self) -> torch.Tensor:
        """(A, n_bins) width of every cell (the gripper's two cells: 1 each)."""
        ones = torch.ones(self.action_dim, 1, device=self.edges.device)
        w = torch.diff(torch.cat([-ones, self.edges, ones], 1), dim=1)
        if GRIPPER_INDEX < self.action_dim:
            w[GRIPPER_INDEX] = 1.0
        return w
