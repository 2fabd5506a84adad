"""Evaluation throughput: episodes per hour with 1 and 2 worker processes, their ratio, and the share of step
time spent in the agent.

    python benchmarks/eval_speed.py                      # random agent, no rendering (as the first rows)
    python benchmarks/eval_speed.py --obs-mode rgb       # random agent on rendered images (an image agent's cost)
    python benchmarks/eval_speed.py --agent scripted --episodes 4

Both runs play the same episodes (the first N of every task-suite list by default) through `run_eval`, into
fresh temporary directories. Episodes per hour = episodes / wall time of the whole run (worker start-up
included). The agent share = time inside `agent.act` / time of the episodes (from the results records). The
machine's load average is printed with each run: other jobs on the same cores lower the 2-process ratio.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")

from csot_bench.eval.config import EvalConfig  # noqa: E402
from csot_bench.eval.runner import run_eval  # noqa: E402


def measure(args, num_envs: int) -> dict:
    with tempfile.TemporaryDirectory() as out:
        kwargs = {"obs_mode": args.obs_mode} if args.agent == "random" and args.obs_mode != "state" else {}
        cfg = EvalConfig(agent=args.agent, agent_kwargs=kwargs, suite=args.suite, split=args.split,
                         episodes=args.episodes, num_envs=num_envs, out=out, progress=False,
                         image_size=args.image_size)
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        records = run_eval(cfg)
        wall = time.perf_counter() - t0
    steps = sum(r["steps"] for r in records)
    episode_time = sum(r["wall_time_s"] for r in records)
    agent_time = sum(r["agent_time_s"] for r in records)
    return {"processes": num_envs, "episodes": len(records), "steps": steps, "wall_s": wall,
            "episodes_per_hour": 3600 * len(records) / wall, "steps_per_s": steps / wall,
            "agent_share": agent_time / episode_time, "load_before": load0, "load_after": os.getloadavg()[0]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--agent", default="random")
    p.add_argument("--obs-mode", default="state", choices=["state", "rgb", "rgbd"], help="random agent only")
    p.add_argument("--suite", default="task")
    p.add_argument("--split", default="all")
    p.add_argument("--episodes", type=int, default=6, help="first N of each list")
    p.add_argument("--image-size", type=int, default=128)
    args = p.parse_args()
    rows = [measure(args, 1), measure(args, 2)]
    print(f"agent {args.agent} (obs {args.obs_mode}), suite {args.suite}/{args.split}, first {args.episodes} per list, "
          f"{os.cpu_count()} CPUs")
    print(f"{'processes':>9s} {'episodes':>8s} {'steps':>6s} {'wall s':>7s} {'episodes/h':>10s} {'steps/s':>8s} "
          f"{'agent share':>11s} {'load avg':>10s}")
    for r in rows:
        print(f"{r['processes']:9d} {r['episodes']:8d} {r['steps']:6d} {r['wall_s']:7.1f} {r['episodes_per_hour']:10.0f} "
              f"{r['steps_per_s']:8.0f} {100 * r['agent_share']:10.2f}% {r['load_before']:4.1f}->{r['load_after']:<4.1f}")
    print(f"2-process / 1-process episodes per hour: {rows[1]['episodes_per_hour'] / rows[0]['episodes_per_hour']:.2f}x "
          f"(goal >= 1.7x)")


if __name__ == "__main__":
    main()
