"""Cost of every learned baseline, measured as `model_cost.py` measures TriRelVLA: parameters, FLOPs, latency.

    .venv/bin/python benchmarks/baseline_cost.py [--json cost.json] [--calls 50] [--agents openvla octo ...]

For each registered learned agent, `tiny` preset (the SB3 agents: their one size), on this CPU, batch 1:
- parameters (M): every weight used to act (Diffusion Policy's EMA copy is not counted twice);
- GFLOPs per inference call (`predict_action_chunk`: one full prediction, all diffusion / decoding steps) and
  per action (divided by `n_action_steps`, the actions executed per prediction), from
  `torch.utils.flop_counter.FlopCounterMode` with eager attention in the transformers models;
- latency: median and mean ms of `select_action` over `--calls` calls (with an action queue: one prediction per
  `n_action_steps` calls, so the median is a queue pop when n_action_steps > 1) and the median ms of one full
  prediction (`predict_action_chunk`).
TriRelVLA's row is measured the same way for reference. The timing helper and the observation builder are
imported from `model_cost.py`. Attention inside `torch.nn.MultiheadAttention` (SDPA kernels on CPU) is not
counted by the FLOP counter: Octo's transformer and the cross-attention poolers are slightly undercounted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from model_cost import observation, timed_ms  # noqa: E402  (TriRelVLA engineer's helpers)
from torch.utils.flop_counter import FlopCounterMode  # noqa: E402

from trirelvla_agent.policies.common.backbones import set_attention  # noqa: E402
from trirelvla_agent.policies.factory import available_agents, get_policy_class, make_policy_config  # noqa: E402

RL_AGENTS = ("sb3-sac", "sb3-ppo")


def n_params(policy) -> int:
    if hasattr(policy, "named_parameters"):
        return sum(p.numel() for n, p in policy.named_parameters() if not n.startswith("ema."))
    return sum(p.numel() for p in policy.parameters())


def image_row(name: str, calls: int, rng: np.random.Generator) -> dict:
    torch.manual_seed(0)
    cfg = make_policy_config(name, "tiny")
    policy = get_policy_class(name)(cfg).eval().requires_grad_(False)  # no grad hooks for the counter
    obs = observation(cfg, rng)
    batch = policy.prepare(obs, batched=False)
    set_attention(policy, "eager")
    with torch.no_grad(), FlopCounterMode(display=False) as fc:
        policy.predict_action_chunk(batch)
    set_attention(policy, "sdpa")
    steps = int(getattr(cfg, "n_action_steps", 1))
    policy.reset()
    sa_med, sa_mean = timed_ms(lambda: policy.select_action(obs), calls)
    full_med, _ = timed_ms(lambda: policy.predict_action_chunk(obs, batched=False), max(5, calls // 5))
    return {
        "agent": name, "obs_mode": getattr(type(policy), "obs_mode", "rgbd"), "params_M": n_params(policy) / 1e6,
        "gflops_per_call": fc.get_total_flops() / 1e9, "gflops_per_action": fc.get_total_flops() / 1e9 / steps,
        "n_action_steps": steps, "select_action_ms": sa_med, "select_action_mean_ms": sa_mean,
        "predict_ms": full_med,
    }  # fmt: skip


def rl_row(name: str, calls: int, rng: np.random.Generator) -> dict:
    policy = get_policy_class(name)(make_policy_config(name, "tiny")).eval()
    state = rng.normal(size=policy.policy.observation_space.shape).astype(np.float32)
    x = torch.as_tensor(state).unsqueeze(0)
    with torch.no_grad(), FlopCounterMode(display=False) as fc:
        policy.policy._predict(x, deterministic=True)
    med, mean = timed_ms(lambda: policy.select_action(state), calls)
    actor = getattr(policy.policy, "actor", None)
    n_act = sum(p.numel() for p in (actor or policy.policy).parameters())
    return {
        "agent": name, "obs_mode": "state (privileged)", "params_M": n_params(policy) / 1e6,
        "acting_params_M": n_act / 1e6, "gflops_per_call": fc.get_total_flops() / 1e9,
        "gflops_per_action": fc.get_total_flops() / 1e9, "n_action_steps": 1, "select_action_ms": med,
        "select_action_mean_ms": mean, "predict_ms": med,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=50, help="timed select_action calls per agent")
    ap.add_argument("--agents", nargs="*", default=None, help="agents to measure (default: every learned one)")
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    args = ap.parse_args()
    torch.set_num_threads(min(2, os.cpu_count() or 1))
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores, torch "
        f"{torch.__version__}, {torch.get_num_threads()} threads, load average {os.getloadavg()[0]:.1f}"
    )
    names = args.agents or sorted(available_agents())
    rng = np.random.default_rng(0)
    rows = [(rl_row if n in RL_AGENTS else image_row)(n, args.calls, rng) for n in names]
    print(
        f"{'agent':17s} {'obs':18s} {'params (M)':>10s} {'GFLOPs/call':>11s} {'GFLOPs/action':>13s} "
        f"{'select_action ms (median/mean)':>31s} {'predict ms':>10s}"
    )
    for r in rows:
        sa = f"{r['select_action_ms']:.3f} / {r['select_action_mean_ms']:.2f}"
        print(
            f"{r['agent']:17s} {r['obs_mode']:18s} {r['params_M']:10.2f} {r['gflops_per_call']:11.4f} "
            f"{r['gflops_per_action']:13.4f} {sa:>31s} {r['predict_ms']:10.2f}"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
