"""Each learned image baseline memorises a few demonstration windows: its training loss, measured on fixed
noise for the diffusion heads, falls at least `FACTOR`-fold (fixed seeds, the micro configs of conftest)."""

from __future__ import annotations

import pytest
import torch
from torch.utils.data import default_collate

from tests.baselines.conftest import IMAGE_AGENTS

FACTOR = 5.0
STEPS = {"openvla": 120, "openvla-oft": 150, "diffusion-policy": 250, "octo": 250, "semanticvla": 150, "cogvla": 150}
LR = {"diffusion-policy": 3e-3, "octo": 1e-3}


def fixed_loss(policy, b) -> float:
    """The loss with the diffusion noise and steps drawn from one seeded generator (deterministic)."""
    with torch.no_grad():
        if "generator" in policy.compute_loss.__code__.co_varnames:
            return float(policy.compute_loss(b, generator=torch.Generator().manual_seed(1))[0])
        return float(policy.compute_loss(b)[0])


@pytest.mark.parametrize("name", IMAGE_AGENTS)
def test_overfits_a_few_windows(name, make_policy):
    policy, ds = make_policy(name, seed=0)
    b = policy.prepare(default_collate([ds[i] for i in (0, 4, 8, 12, 16, 20)]))  # tokenize and normalise once
    opt = torch.optim.AdamW(policy.parameters(), lr=LR.get(name, 2e-3), weight_decay=0.0)
    policy.train()
    first = fixed_loss(policy, b)
    torch.manual_seed(0)
    for _ in range(STEPS[name]):
        loss, _ = policy(b)
        opt.zero_grad()
        loss.backward()
        opt.step()
    final = fixed_loss(policy, b)
    assert final * FACTOR <= first, (name, first, final)
