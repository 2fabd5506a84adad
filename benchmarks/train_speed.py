"""Training throughput of every agent learned from demonstrations, with the data loader in the loop.

    .venv/bin/python benchmarks/train_speed.py [--steps 20] [--batch-size 32] [--threads 1] [--json speed.json]
    .venv/bin/python benchmarks/train_speed.py --agents trirelvla diffusion-policy --data demos.hdf5
    .venv/bin/python benchmarks/train_speed.py --side-by-side      # 1 process x 2 threads vs 2 processes x 1 thread

For each agent of `trirelvla_agent.policies` whose policy learns from demonstrations (`learns_online` False), at
its `tiny` preset, the training step of `csot-train` is timed as the trainer runs it: a `DemoWindowDataset` over
a demo file (the policy's `dataset_keys`, the config's `obs_horizon` and `chunk_size`), a shuffled `DataLoader`
(`--batch-size`, `--num-workers`, drop_last), `policy.set_normalization(dataset.stats)`, then per step: fetch the
batch, the scratch recipe's random shift (`--shift-pad`, default 4 px; part of the step time),
`loss, logs = policy(batch)`, zero_grad, backward, clip the gradient norm to 1.0, AdamW step,
`policy.after_optimizer_step()`. `--warmup` untimed steps come first, then `--steps` timed ones (the loader is
restarted at the end of each epoch, as the trainer does; that restart is part of the loader wait).

Reported per agent: trainable parameters, samples/s (batch size x steps / time), ms per step, the share of the
step time spent waiting for the next batch (`next(iterator)`: reading and decoding the HDF5 windows, collation),
GFLOPs of one training step (forward + backward, from `torch.utils.flop_counter.FlopCounterMode` with eager
attention, measured once on one batch), the achieved GFLOP/s (those FLOPs / the measured mean step time,
loader wait included) and its ratio to a matmul peak measured in the same run at the same thread count (best of
`--peak-repeats` fp32 `torch.mm` of `--peak-size`^2 matrices, 2 n^3 FLOPs each; measured before and after the
agents, the higher taken). Attention inside `torch.nn.MultiheadAttention` (SDPA kernels) is not counted by the
FLOP counter, so Octo's transformer and the cross-attention poolers are slightly undercounted; elementwise
work (normalisation, the optimizer, Diffusion Policy's EMA update) is not counted either. TriRelVLA is timed with
every module trainable (no `set_stage`: the from-scratch setting; the paper's stages freeze parts of it).

`--side-by-side` answers "one run with two threads, or two one-thread runs at once?" for TriRelVLA: it times one
process with 2 threads, then starts two copies of this script (`--agents trirelvla --threads 1`) at the same
time, whose timed steps start together (a file barrier after their warm-up), and prints the combined samples/s
of each arrangement and their ratio.

Without `--data` a small demo file is generated into a temporary folder first (`csot-generate --suite scene
--split train --episodes-per-task 2 --tasks reach lift --depth`, about 140 frames, a few seconds); TriRelVLA
needs depth. On a machine shared with other jobs every speed is a lower bound; the load average is printed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import torch  # noqa: E402
from torch.utils.data import DataLoader  # noqa: E402
from torch.utils.flop_counter import FlopCounterMode  # noqa: E402

from trirelvla_agent.data import DemoWindowDataset  # noqa: E402
from trirelvla_agent.policies.common.backbones import set_attention  # noqa: E402
from trirelvla_agent.policies.factory import available_agents, get_policy_class, make_policy_config  # noqa: E402
from trirelvla_agent.train.augment import RandomShift  # noqa: E402

SIDE_BY_SIDE_AGENT = "trirelvla"


def demo_agents(names: list[str] | None = None) -> tuple[list[str], dict[str, str]]:
    """(the agents of `names`, default every registered one, whose policy learns from demonstrations (not online
    from reward), {name: error} of those whose policy class cannot be imported)."""
    found, broken = [], {}
    for n in names or list(available_agents()):
        try:
            if not get_policy_class(n).learns_online:
                found.append(n)
        except (ImportError, TypeError) as exc:  # a policy folder without a working modeling module
            broken[n] = f"{type(exc).__name__}: {exc}"
    return found, broken


def machine_info() -> dict[str, Any]:
    """The machine, torch build, thread count and current load average."""
    return {
        "machine": platform.processor() or platform.machine(),
        "cpu_cores": os.cpu_count(),
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "load_average": os.getloadavg()[0],
    }


def generate_demos(folder: str) -> str:
    """A small demo file with depth (4 demos of scene/train reach + lift) in `folder`; returns its path."""
    out = str(Path(folder) / "demos.hdf5")
    cmd = [
        sys.executable, "-c", "from csot_bench.data.generate import main; raise SystemExit(main())",
        "--suite", "scene", "--split", "train", "--episodes-per-task", "2", "--tasks", "reach", "lift",
        "--depth", "--workers", "0", "--no-progress", "--out", out,
    ]  # fmt: skip
    env = {**os.environ, "MUJOCO_GL": "egl"}
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return out


def matmul_peak(size: int, repeats: int) -> float:
    """Best fp32 `torch.mm` rate of two size x size matrices over `repeats` calls (after one warm-up), GFLOP/s."""
    a, b = torch.randn(size, size), torch.randn(size, size)
    torch.mm(a, b)
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        torch.mm(a, b)
        best = min(best, time.perf_counter() - t)
    return 2 * size**3 / best / 1e9


def batches(loader: DataLoader) -> Iterator[dict[str, Any]]:
    """Batches of `loader` forever, a new epoch (a new shuffled pass) when one ends."""
    while True:
        yield from loader


def step_flops(policy: torch.nn.Module, batch: dict[str, Any]) -> float:
    """FLOPs of one forward + backward on `batch` (eager attention, so the attention matmuls are counted)."""
    configs = [m.config for m in policy.modules() if hasattr(getattr(m, "config", None), "_attn_implementation")]
    before = [c._attn_implementation for c in configs]
    set_attention(policy, "eager")
    with FlopCounterMode(display=False) as fc:
        loss, _ = policy(batch)
        loss.backward()
    for c, attn in zip(configs, before):  # back to what the policy trains with (sdpa)
        c._attn_implementation = attn
    policy.zero_grad(set_to_none=True)
    return float(fc.get_total_flops())


def wait_at_barrier(barrier: str, parties: int, timeout_s: float = 300.0) -> None:
    """Mark this process as ready in `barrier` (a folder) and wait until `parties` processes are."""
    folder = Path(barrier)
    (folder / f"ready.{os.getpid()}").touch()
    deadline = time.monotonic() + timeout_s
    while len(list(folder.glob("ready.*"))) < parties:
        if time.monotonic() > deadline:
            raise TimeoutError(f"barrier {barrier}: fewer than {parties} processes ready after {timeout_s:.0f} s")
        time.sleep(0.01)


def time_agent(name: str, data: list[str], args: argparse.Namespace, barrier: str | None = None) -> dict[str, Any]:
    """Time `args.steps` training steps of agent `name` (tiny preset) on `data`; returns its row."""
    torch.manual_seed(0)
    config = make_policy_config(name, "tiny")
    policy = get_policy_class(name)(config)
    dataset = DemoWindowDataset(
        data, obs_horizon=config.obs_horizon, action_horizon=config.chunk_size, keys=policy.dataset_keys,
        cache_dir=args.cache_dir,
    )  # fmt: skip
    if len(dataset) < args.batch_size:
        raise ValueError(f"{data} has {len(dataset)} windows, fewer than one batch of {args.batch_size}")
    policy.set_normalization(dataset.stats)
    dataset = policy.training_dataset(dataset)  # as csot-train: e.g. CoA-VLA's affordance targets
    policy.train()
    params = [p for p in policy.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=1e-4, weight_decay=0.01)
    loader = DataLoader(
        dataset, batch_size=args.batch_size, shuffle=True, num_workers=args.num_workers, drop_last=True,
        generator=torch.Generator().manual_seed(0),
    )  # fmt: skip
    it = batches(loader)
    flops = step_flops(policy, next(it))
    shift, gen = RandomShift(args.shift_pad), torch.Generator().manual_seed(0)

    def step() -> tuple[float, float, float]:
        """(seconds waiting for the batch, seconds of the whole step, loss)."""
        t0 = time.perf_counter()
        batch = next(it)
        t1 = time.perf_counter()
        batch = shift(batch, gen)
        loss, logs = policy(batch)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 1.0)
        opt.step()
        policy.after_optimizer_step()
        return t1 - t0, time.perf_counter() - t0, float(logs["loss"])

    for _ in range(args.warmup):
        step()
    if barrier is not None:
        wait_at_barrier(barrier, 2)
    load0, t_start = os.getloadavg()[0], time.time()
    waits, totals, losses = [], [], []
    for _ in range(args.steps):
        w, t, loss = step()
        waits.append(w)
        totals.append(t)
        losses.append(loss)
    total = sum(totals)
    return {
        "agent": name, "obs_mode": type(policy).obs_mode, "windows": len(dataset),
        "trainable_params_M": sum(p.numel() for p in params) / 1e6, "batch_size": args.batch_size,
        "steps": args.steps, "threads": torch.get_num_threads(),
        "samples_per_s": args.batch_size * args.steps / total, "ms_per_step": 1000 * total / args.steps,
        "loader_share": sum(waits) / total, "gflops_per_step": flops / 1e9,
        "achieved_gflops_per_s": flops / 1e9 / (total / args.steps), "first_loss": losses[0], "last_loss": losses[-1],
        "start_time": t_start, "end_time": time.time(), "load_average": (load0 + os.getloadavg()[0]) / 2,
    }  # fmt: skip


def print_rows(rows: list[dict[str, Any]], peak: float) -> None:
    print(
        f"{'agent':17s} {'obs':5s} {'trainable (M)':>13s} {'samples/s':>10s} {'ms/step':>9s} {'loader':>7s} "
        f"{'GFLOPs/step':>11s} {'GFLOP/s':>8s} {'of peak':>8s} {'loss first->last':>17s}"
    )
    for r in rows:
        loss = f"{r['first_loss']:.3f}->{r['last_loss']:.3f}"
        print(
            f"{r['agent']:17s} {r['obs_mode']:5s} {r['trainable_params_M']:13.2f} {r['samples_per_s']:10.1f} "
            f"{r['ms_per_step']:9.1f} {100 * r['loader_share']:6.1f}% {r['gflops_per_step']:11.3f} "
            f"{r['achieved_gflops_per_s']:8.2f} {100 * r['achieved_gflops_per_s'] / peak:7.1f}% {loss:>17s}"
        )


def child_command(args: argparse.Namespace, data: list[str], json_path: str, barrier: str) -> list[str]:
    """This script, timing the side-by-side agent with one thread and writing its row to `json_path`."""
    return [
        sys.executable, str(Path(__file__).resolve()), "--agents", SIDE_BY_SIDE_AGENT, "--threads", "1",
        "--steps", str(args.steps), "--warmup", str(args.warmup), "--batch-size", str(args.batch_size),
        "--num-workers", str(args.num_workers), "--peak-repeats", "0", "--data", *data, "--json", json_path,
        "--barrier", barrier, "--shift-pad", str(args.shift_pad),
        *(["--cache-dir", args.cache_dir] if args.cache_dir else []),
    ]  # fmt: skip


def side_by_side(args: argparse.Namespace, data: list[str]) -> dict[str, Any]:
    """TriRelVLA: one process with 2 threads, then two 1-thread processes at once; combined samples/s of each."""
    torch.set_num_threads(2)
    one = time_agent(SIDE_BY_SIDE_AGENT, data, args)
    with tempfile.TemporaryDirectory(prefix="train_speed_") as tmp:
        barrier = str(Path(tmp) / "barrier")
        Path(barrier).mkdir()
        outs = [str(Path(tmp) / f"proc{k}.json") for k in range(2)]
        env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
        procs = [
            subprocess.Popen(child_command(args, data, o, barrier), env=env, stdout=subprocess.DEVNULL) for o in outs
        ]
        codes = [p.wait() for p in procs]
        if any(codes):
            raise RuntimeError(f"side-by-side processes exited with {codes}")
        two = [json.loads(Path(o).read_text())["rows"][0] for o in outs]
    overlap = min(r["end_time"] for r in two) - max(r["start_time"] for r in two)
    span = max(r["end_time"] for r in two) - min(r["start_time"] for r in two)
    combined = sum(r["samples_per_s"] for r in two)
    return {
        "agent": SIDE_BY_SIDE_AGENT, "one_process_2_threads": one, "two_processes_1_thread": two,
        "one_process_samples_per_s": one["samples_per_s"], "two_processes_samples_per_s": combined,
        "ratio": combined / one["samples_per_s"], "overlap_share": max(0.0, overlap) / span,
    }  # fmt: skip


def print_side_by_side(res: dict[str, Any]) -> None:
    one, two = res["one_process_2_threads"], res["two_processes_1_thread"]
    print(f"{res['agent']}, batch {one['batch_size']}, {one['steps']} timed steps per process")
    print(f"{'arrangement':34s} {'samples/s':>10s} {'ms/step':>9s} {'loader':>7s} {'load avg':>8s}")
    print(
        f"{'1 process x 2 threads':34s} {one['samples_per_s']:10.1f} {one['ms_per_step']:9.1f} "
        f"{100 * one['loader_share']:6.1f}% {one['load_average']:8.1f}"
    )
    for k, r in enumerate(two):
        print(
            f"{f'  process {k + 1} of 2 (1 thread)':34s} {r['samples_per_s']:10.1f} {r['ms_per_step']:9.1f} "
            f"{100 * r['loader_share']:6.1f}% {r['load_average']:8.1f}"
        )
    print(f"{'2 processes x 1 thread, combined':34s} {res['two_processes_samples_per_s']:10.1f}")
    print(
        f"2 processes x 1 thread / 1 process x 2 threads: {res['ratio']:.2f}x "
        f"(the two timed windows overlapped for {100 * res['overlap_share']:.0f}% of their span)"
    )
    cores = os.cpu_count() or 1
    if one["load_average"] > cores:
        print(
            f"load average {one['load_average']:.1f} > {cores} cores: other jobs share the cores, and the OpenMP "
            "threads of a multi-threaded step wait for each other, so the 2-thread figure suffers most"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--agents", nargs="*", default=None, help="agents to time (default: every demo-learned one)")
    ap.add_argument("--data", nargs="+", default=None, help="demo HDF5 files with depth (default: generate one)")
    ap.add_argument("--cache-dir", default=None, help="memory-mapped frame cache of --data (as csot-train --cache-dir)")
    ap.add_argument("--shift-pad", type=int, default=4, help="random-shift augmentation in pixels (scratch recipe)")
    ap.add_argument("--steps", type=int, default=20, help="timed training steps per agent")
    ap.add_argument("--warmup", type=int, default=3, help="untimed steps before them")
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--num-workers", type=int, default=0, help="DataLoader worker processes (csot-train's default 0)")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads (torch.set_num_threads)")
    ap.add_argument("--peak-size", type=int, default=1024, help="matrix size of the matmul peak")
    ap.add_argument("--peak-repeats", type=int, default=10, help="matmul calls per peak measurement (best taken)")
    ap.add_argument("--side-by-side", action="store_true", help="1 process x 2 threads vs 2 x 1 thread (TriRelVLA)")
    ap.add_argument("--json", default=None, help="also write the results to this file")
    ap.add_argument("--barrier", default=None, help=argparse.SUPPRESS)  # internal: side-by-side start barrier
    args = ap.parse_args()
    if args.steps < 1 or args.warmup < 0 or args.batch_size < 1:
        ap.error("--steps and --batch-size must be >= 1, --warmup >= 0")
    registered = list(available_agents())
    unknown = [n for n in args.agents or [] if n not in registered]
    if unknown:
        ap.error(f"unknown agents {unknown}; registered: {registered}")
    names, broken = demo_agents(args.agents)
    if args.agents and (set(args.agents) - set(names)):
        ap.error(f"not agents learned from demonstrations (or not importable): {sorted(set(args.agents) - set(names))}")
    for n, err in broken.items():
        print(f"skipped {n}: its policy class cannot be imported ({err})", file=sys.stderr)
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory(prefix="train_speed_data_") as tmp:
        data = args.data or [generate_demos(tmp)]
        info = machine_info()
        if args.side_by_side:
            print(
                f"machine: {info['machine']}, {info['cpu_cores']} CPU cores, torch {info['torch']}, "
                f"load average {info['load_average']:.1f}; data {' '.join(Path(d).name for d in data) if args.data else 'generated'}"
            )
            res = side_by_side(args, data)
            print_side_by_side(res)
            result: dict[str, Any] = {**info, "side_by_side": res}
        else:
            peak0 = matmul_peak(args.peak_size, args.peak_repeats) if args.peak_repeats else float("nan")
            rows = [time_agent(n, data, args, args.barrier) for n in names]
            peak1 = matmul_peak(args.peak_size, args.peak_repeats) if args.peak_repeats else float("nan")
            peak = max(peak0, peak1)
            print(
                f"machine: {info['machine']}, {info['cpu_cores']} CPU cores, torch {info['torch']}, "
                f"{info['threads']} threads, load average {info['load_average']:.1f} -> {os.getloadavg()[0]:.1f}"
            )
            print(
                f"data: {data if args.data else 'generated (scene/train reach + lift, 2 demos each)'}, "
                f"{rows[0]['windows']} windows; batch {args.batch_size}, {args.warmup} warm-up + {args.steps} timed "
                f"steps, {args.num_workers} loader workers"
            )
            print(
                f"matmul peak: fp32 torch.mm {args.peak_size}^2, best of {args.peak_repeats}: {peak:.1f} GFLOP/s "
                f"({peak0:.1f} before, {peak1:.1f} after the agents)"
            )
            print_rows(rows, peak)
            print(
                "GFLOPs/step: forward + backward from FlopCounterMode; attention inside nn.MultiheadAttention "
                "(SDPA) and elementwise work are not counted, so GFLOP/s and its share of peak are lower bounds."
            )
            result = {**info, "matmul_peak_gflops_per_s": peak, "peak_size": args.peak_size, "rows": rows}
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
