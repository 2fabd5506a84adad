"""Cost of TriRelVLA (cf. paper Table 7): parameters, forward FLOPs, latency, peak memory.

    .venv/bin/python benchmarks/model_cost.py [--json cost.json] [--calls 100]

- tiny preset, on this CPU with real weights: FLOPs of one forward at batch 1, the median (and mean) latency
  of `select_action` over 100 calls (an action queue: one forward per `n_action_steps` calls, so the median is
  a queue pop) and the median of `predict_action_chunk` (one full forward each call, the worst-case step),
  and peak memory: inference (parameters + peak live tensors of one forward) and one stage-3 training step
  at batch 1 (parameters + AdamW moments of the trainable ones + peak live activations and gradients).
- paper preset (SigLIP-so400m, DINOv2-L, Qwen3-4B), built on the meta device: parameters, FLOPs and the same
  two memory figures at batch 1 (weights, activations and gradients counted in bf16 - fp32 on meta, halved -
  AdamW moments in fp32). Both are shown with and without the bottleneck, and against the basic architecture (every
  visual token into the same LLM).
FLOPs come from `torch.utils.flop_counter.FlopCounterMode` with eager attention (SDPA counts zero on CPU).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
import weakref
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from torch.utils._python_dispatch import TorchDispatchMode  # noqa: E402
from torch.utils.flop_counter import FlopCounterMode  # noqa: E402

from trirelvla_agent.policies.common.backbones import set_attention  # noqa: E402
from trirelvla_agent.policies.trirelvla import ABLATIONS, TriRelVLAConfig  # noqa: E402
from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy  # noqa: E402

VARIANTS = {"trirelvla": {}, "no_bottleneck": ABLATIONS["no_bottleneck"], "basic": ABLATIONS["basic"]}


class PeakLiveTensors(TorchDispatchMode):
    """Peak bytes of tensors allocated by ops (views and in-place ops excluded), freed when collected."""

    def __init__(self) -> None:
        super().__init__()
        self.live = self.peak = 0

    def _free(self, n: int) -> None:
        self.live -= n

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        out = func(*args, **(kwargs or {}))
        if func.is_view or func._schema.is_mutable:
            return out
        for t in out if isinstance(out, (tuple, list)) else (out,):
            if isinstance(t, torch.Tensor):
                n = t.numel() * t.element_size()
                self.live += n
                weakref.finalize(t, self._free, n)
        self.peak = max(self.peak, self.live)
        return out


def model_batch(cfg: TriRelVLAConfig, device: str) -> dict[str, torch.Tensor]:
    """A batch-1 model input (what the processor makes from one observation), on any device."""
    V, s, L = len(cfg.cameras), cfg.image_size, cfg.max_text_len
    K = torch.tensor([[150.0, 0, s / 2], [0, 150.0, s / 2], [0, 0, 1]])
    return {
        "images": torch.rand(1, V, 3, s, s).to(device),
        "depth": torch.ones(1, V, s, s).to(device),
        "intrinsics": K.expand(1, V, 3, 3).to(device),
        "extrinsics": torch.eye(4).expand(1, V, 4, 4).to(device),
        "proprio": torch.rand(1, cfg.proprio_dim).to(device),
        "proprio_norm": torch.rand(1, cfg.proprio_dim).to(device),
        "input_ids": torch.randint(1, 1000, (1, L)).to(device),
        "attention_mask": torch.ones(1, L, dtype=torch.long).to(device),
    }


def count(policy: TriRelVLAPolicy, batch: dict) -> tuple[float, int]:
    policy.requires_grad_(False)  # inference; FlopCounterMode's module tracker needs no grad hooks
    set_attention(policy, "eager")
    with torch.no_grad(), FlopCounterMode(display=False) as fc:
        policy._actions(batch)
    with torch.no_grad(), PeakLiveTensors() as mem:
        policy._actions(batch)
    set_attention(policy, "sdpa")
    return fc.get_total_flops() / 1e9, mem.peak


def train_peak(policy: TriRelVLAPolicy, batch: dict) -> tuple[int, int]:
    """(peak live bytes of one stage-3 forward + backward, trainable parameters) at this batch."""
    policy.set_stage(3)
    set_attention(policy, "eager")
    batch = {**batch, "actions": torch.zeros(1, policy.config.chunk_size, 7, device=batch["images"].device)}
    with PeakLiveTensors() as mem:
        pred, _ = policy._actions(batch)
        (pred - batch["actions"]).abs().mean().backward()
    set_attention(policy, "sdpa")
    return mem.peak, sum(p.numel() for p in policy.parameters() if p.requires_grad)


def observation(cfg: TriRelVLAConfig, rng: np.random.Generator) -> dict:
    s = cfg.image_size
    obs = {"proprio": rng.normal(size=15).astype(np.float32), "instruction": "put the red block on the plate"}
    for cam in cfg.cameras:
        obs[f"{cam}_rgb"] = rng.integers(0, 255, (s, s, 3), dtype=np.uint8)
        obs[f"{cam}_depth"] = rng.uniform(0.5, 1.5, (s, s)).astype(np.float32)
        obs[f"{cam}_intrinsics"] = np.array([[150, 0, s / 2], [0, 150, s / 2], [0, 0, 1]], np.float32)
        obs[f"{cam}_extrinsics"] = np.eye(4, dtype=np.float32)
    return obs


def timed_ms(fn, calls: int) -> tuple[float, float]:
    """(median, mean) milliseconds per call over `calls` calls, after 10 warm-up calls."""
    for _ in range(10):
        fn()
    times = []
    for _ in range(calls):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1000 * statistics.median(times), 1000 * statistics.fmean(times)


def tiny_rows(calls: int) -> list[dict]:
    rows, rng = [], np.random.default_rng(0)
    for name, overrides in VARIANTS.items():
        torch.manual_seed(0)
        cfg = TriRelVLAConfig.from_preset("tiny", **overrides)
        policy = TriRelVLAPolicy(cfg).eval()
        obs = observation(cfg, rng)
        batch = policy.prepare(obs, batched=False)
        gflops, act_bytes = count(policy, batch)
        param_bytes = sum(p.numel() * p.element_size() for p in policy.parameters())
        sa_med, sa_mean = timed_ms(lambda: policy.select_action(obs), calls)  # noqa: B023
        fw_med, _ = timed_ms(lambda: policy.predict_action_chunk(obs, batched=False), calls)  # noqa: B023
        train_bytes, trainable = train_peak(TriRelVLAPolicy(cfg), batch)
        rows.append({
            "preset": "tiny", "variant": name, "params_M": sum(p.numel() for p in policy.parameters()) / 1e6,
            "gflops": gflops, "infer_mem_MB": (param_bytes + act_bytes) / 2**20,
            "train_mem_MB": (param_bytes + 8 * trainable + train_bytes) / 2**20,
            "select_action_ms": sa_med, "select_action_mean_ms": sa_mean, "forward_ms": fw_med,
        })  # fmt: skip
    return rows


def paper_rows() -> list[dict]:
    rows = []
    for name, overrides in VARIANTS.items():
        cfg = TriRelVLAConfig.from_preset("paper", **overrides)
        with torch.device("meta"):
            policy = TriRelVLAPolicy(cfg, tokenizer=object()).eval()
            trained = TriRelVLAPolicy(cfg, tokenizer=object())
        batch = model_batch(cfg, "meta")
        gflops, act_bytes = count(policy, batch)
        train_bytes, trainable = train_peak(trained, batch)
        n = sum(p.numel() for p in policy.parameters())
        rows.append({
            "preset": "paper (meta)", "variant": name, "params_M": n / 1e6, "gflops": gflops,
            "infer_mem_MB": (2 * n + act_bytes / 2) / 2**20,
            "train_mem_MB": (2 * n + 8 * trainable + train_bytes / 2) / 2**20,
            "select_action_ms": None, "select_action_mean_ms": None, "forward_ms": None,
        })  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=100, help="timed select_action calls")
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    ap.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's choice)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores, "
        f"torch {torch.__version__}, {torch.get_num_threads()} threads, load average {os.getloadavg()[0]:.1f}"
    )
    rows = tiny_rows(args.calls) + paper_rows()
    print(
        f"{'preset':13s} {'variant':14s} {'params (M)':>11s} {'GFLOPs':>10s} {'infer mem (MB)':>15s} "
        f"{'train mem (MB)':>15s} {'select_action ms (median/mean)':>31s} {'forward ms':>11s}"
    )
    for r in rows:
        sa = "-" if r["select_action_ms"] is None else f"{r['select_action_ms']:.3f} / {r['select_action_mean_ms']:.2f}"
        fw = "-" if r["forward_ms"] is None else f"{r['forward_ms']:.2f}"
        print(
            f"{r['preset']:13s} {r['variant']:14s} {r['params_M']:11.2f} {r['gflops']:10.3f} "
            f"{r['infer_mem_MB']:15.1f} {r['train_mem_MB']:15.1f} {sa:>31s} {fw:>11s}"
        )
    for preset in ("tiny", "paper (meta)"):
        by = {r["variant"]: r for r in rows if r["preset"] == preset}
        print(
            f"{preset}: TriRelVLA / basic forward FLOPs = {by['trirelvla']['gflops'] / by['basic']['gflops']:.3f}; "
            f"bottleneck: {by['no_bottleneck']['gflops']:.2f} -> {by['trirelvla']['gflops']:.2f} GFLOPs, "
            f"train mem {by['no_bottleneck']['train_mem_MB']:.0f} -> {by['trirelvla']['train_mem_MB']:.0f} MB"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
