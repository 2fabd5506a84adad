"""Each learned image baseline memorises a few demonstration windows: its training loss, measured on fixed
noise for the diffusion heads (mean over 4 seeded draws), falls at least `FACTOR`-fold (fixed seeds, the micro
configs of conftest). Diffusion Policy's U-Net needs ~1000 steps for that (epsilon-MSE over 100 noise levels);
its check, Octo's and OpenVLA-OFT's are marked slow (minutes on loaded shared cores); the SB3 agents learn from reward, not windows (see test_sb3.py)."""

from __future__ import annotations

import pytest
import torch
from torch.utils.data import default_collate

from tests.baselines.conftest import IMAGE_AGENTS

FACTOR = 5.0
STEPS = {"openvla": 100, "openvla-oft": 120, "diffusion-policy": 1000, "octo": 250, "semanticvla": 150, "cogvla": 150,
         "cogact": 300, "spatialvla": 150, "coa-vla": 150}  # fmt: skip
LR = {"diffusion-policy": 1e-3, "octo": 1e-3}
SLOW = ("diffusion-policy", "octo", "openvla-oft", "cogact", "spatialvla", "coa-vla")
"""Checks over ~1 minute on two shared cores (Octo: 12 s quiet, 545 s at load 13; OFT: 29 s / 244 s)."""
FAST = [n for n in IMAGE_AGENTS if n not in SLOW]


def fixed_loss(policy, b) -> float:
    """The loss with the diffusion noise and steps drawn from one seeded generator (deterministic)."""
    with torch.no_grad():
        if "generator" in policy.compute_loss.__code__.co_varnames:
            draws = [policy.compute_loss(b, generator=torch.Generator().manual_seed(s))[0] for s in range(4)]
            return float(sum(draws)) / len(draws)
        return float(policy.compute_loss(b)[0])


def overfit(name: str, make_policy, **overrides) -> None:
    policy, ds = make_policy(name, seed=0, **overrides)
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


@pytest.mark.parametrize("name", FAST)
def test_overfits_a_few_windows(name, make_policy):
    overfit(name, make_policy)


@pytest.mark.slow
def test_diffusion_policy_overfits_a_few_windows(make_policy):
    overfit("diffusion-policy", make_policy, down_dims=(32, 64))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["octo", "openvla-oft"])
def test_slow_overfits_a_few_windows(name, make_policy):
    overfit(name, make_policy)
