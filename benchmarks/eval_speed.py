"""Evaluation throughput: episodes per hour with 1 and 2 worker processes, their ratio, and the share of step
time spent in the agent.

    python benchmarks/eval_speed.py                      # random agent, no rendering (as the first rows)
    python benchmarks/eval_speed.py --obs-mode rgb       # random agent on rendered 128 px images (an image agent's cost)
    python benchmarks/eval_speed.py --agent scripted --episodes 4
    python benchmarks/eval_speed.py --agent trirelvla --episodes 2 [--checkpoint DIR]   # a learned agent, rendered

Both settings play the same episodes (the first N of every task-suite list by default) through `run_eval`, into
fresh temporary directories, alternating 1, 2, 1, 2, ... `--repeats` times; the best run of each is reported
(the least disturbed by other jobs). Episodes per hour = episodes / wall time of the whole run, worker start-up
included. Busy = summed episode time / wall time: how many workers the harness kept playing on average (2.0
is the most 2 processes can give; below it, start-up or the parent is the bottleneck). Agent share = time inside `agent.act` / time of the episodes. CPU s/episode comes from the workers'
own process time, so it shows the per-episode cost even when other jobs share the cores; the load average of
each best run is printed because other jobs on the same cores lower the 2-process ratio.

A learned agent (any agent of `trirelvla_agent.policies`, e.g. `--agent trirelvla`) is rendered in the obs mode
its policy class declares (TriRelVLA: rgbd, RGB + depth + camera parameters), as `csot-eval` does. Without
`--checkpoint` it is a randomly initialised policy of `--preset` (default tiny) saved with `save_pretrained` to
a temporary folder: its speed is that of a trained one of the same preset (the same network, the same number
of forward calls), though its episodes fail and so run to their step limit. The in-process (1-process) run
uses `--threads` torch threads (default 1, what each worker process gets).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time
from collections.abc import Iterator
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

from csot_bench.eval.config import EvalConfig  # noqa: E402
from csot_bench.eval.runner import run_eval  # noqa: E402


def learned_obs_mode(agent: str) -> str | None:
    """The obs mode of `agent`'s policy class if it is an agent of `trirelvla_agent.policies`, else None."""
    try:
        from trirelvla_agent.policies.factory import available_agents, get_policy_class
    except ImportError:
        return None
    return get_policy_class(agent).obs_mode if agent in available_agents() else None


@contextlib.contextmanager
def random_checkpoint(agent: str, preset: str) -> Iterator[str]:
    """A randomly initialised policy of `agent` at `preset`, saved with `save_pretrained` to a temporary folder."""
    import torch

    from trirelvla_agent.policies.factory import make_policy, make_policy_config

    torch.manual_seed(0)
    policy = make_policy(make_policy_config(agent, preset))
    with tempfile.TemporaryDirectory(prefix="eval_speed_ckpt_") as folder:
        yield str(policy.save_pretrained(folder))


def measure(args: argparse.Namespace, num_envs: int) -> dict[str, Any]:
    """One `run_eval` with `num_envs` processes into a fresh temporary folder; its speed figures."""
    with tempfile.TemporaryDirectory() as out:
        kwargs = {"obs_mode": args.obs_mode} if args.agent == "random" and args.obs_mode != "state" else {}
        cfg = EvalConfig(
            agent=args.agent,
            checkpoint=args.checkpoint,
            agent_kwargs=kwargs,
            suite=args.suite,
            split=args.split,
            episodes=args.episodes,
            num_envs=num_envs,
            out=out,
            progress=False,
            image_size=args.image_size,
        )
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        records = run_eval(cfg)
        wall = time.perf_counter() - t0
    errors = [r["error"] for r in records if r.get("error")]
    if errors:
        raise RuntimeError(f"{len(errors)} of {len(records)} episodes failed with an error, first: {errors[0]}")
    steps = sum(r["steps"] for r in records)
    episode_time = sum(r["wall_time_s"] for r in records)
    return {
        "processes": num_envs,
        "episodes": len(records),
        "steps": steps,
        "wall_s": wall,
        "episodes_per_hour": 3600 * len(records) / wall,
        "steps_per_s": steps / wall,
        "agent_share": sum(r["agent_time_s"] for r in records) / episode_time,
        "cpu_per_episode": sum(r["cpu_time_s"] for r in records) / len(records),
        "busy": episode_time / wall,
        "load": (load0 + os.getloadavg()[0]) / 2,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--agent", default="random", help="agent name (csot-eval --list-agents)")
    p.add_argument("--checkpoint", default=None, help="weights of a learned agent (default: a random-init one)")
    p.add_argument("--preset", default="tiny", help="size preset of the random-init learned agent")
    p.add_argument("--threads", type=int, default=1, help="torch threads of the in-process run (learned agents)")
    p.add_argument("--obs-mode", default="state", choices=["state", "rgb", "rgbd"], help="random agent only")
    p.add_argument("--suite", default="task")
    p.add_argument("--split", default="all")
    p.add_argument("--episodes", type=int, default=10, help="first N of each list")
    p.add_argument("--image-size", type=int, default=128)
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args()
    learned = learned_obs_mode(args.agent)
    with contextlib.ExitStack() as stack:
        weights = args.checkpoint or "given"
        if learned is not None:
            import torch

            torch.set_num_threads(args.threads)
            if args.checkpoint is None:
                args.checkpoint = stack.enter_context(random_checkpoint(args.agent, args.preset))
                weights = (
                    f"randomly initialised {args.preset} preset (the per-step speed of trained weights; its "
                    "episodes fail, so they run to the step limit)"
                )
        runs = {1: [], 2: []}
        for _ in range(args.repeats):
            for k in (1, 2):
                runs[k].append(measure(args, k))
    best = [max(runs[k], key=lambda r: r["episodes_per_hour"]) for k in (1, 2)]
    obs_mode = learned or args.obs_mode
    print(
        f"agent {args.agent} (obs {obs_mode}), suite {args.suite}/{args.split}, first {args.episodes} per list, "
        f"{os.cpu_count()} CPUs, best of {args.repeats}"
    )
    if learned is not None:
        print(
            f"weights: {weights}; in-process run with {args.threads} torch thread(s), workers with 1; "
            f"{args.image_size} px images"
        )
    print(
        f"{'processes':>9s} {'episodes':>8s} {'steps':>6s} {'wall s':>7s} {'episodes/h':>10s} {'steps/s':>8s} "
        f"{'CPU s/ep':>8s} {'busy':>5s} {'agent share':>11s} {'load avg':>8s}"
    )
    for r in best:
        print(
            f"{r['processes']:9d} {r['episodes']:8d} {r['steps']:6d} {r['wall_s']:7.1f} {r['episodes_per_hour']:10.0f} "
            f"{r['steps_per_s']:8.0f} {r['cpu_per_episode']:8.3f} {r['busy']:5.2f} {100 * r['agent_share']:10.2f}% {r['load']:8.1f}"
        )
    print(
        f"2-process / 1-process episodes per hour: {best[1]['episodes_per_hour'] / best[0]['episodes_per_hour']:.2f}x "
        f"(goal >= 1.7x)"
    )
    est = (best[1]["busy"] / best[1]["cpu_per_episode"]) / (best[0]["busy"] / best[0]["cpu_per_episode"])
    print(f"estimated ratio with a free core per worker (busy x episodes per CPU-second): {est:.2f}x")
    print(
        "all runs (episodes/h): "
        + "; ".join(f"{k} proc: " + ", ".join(f"{r['episodes_per_hour']:.0f}" for r in runs[k]) for k in (1, 2))
    )


if __name__ == "__main__":
    main()
