"""Step and render rates of the external suites beside the unwrapped Meta-World and Fetch envs, in one run.

    MUJOCO_GL=egl python benchmarks/external_speed.py [--steps 300] [--size 128]

Per (simulator, task): native env step rate (no rendering), native `render()` rate (one RGB camera at SxS through
the package's own MujocoRenderer), then the CSOT wrapper: step rate in `obs_mode="state"` (no rendering),
`render()` rate (agentview RGB), and the step rate with the full observation (agentview + wrist RGB and label
masks at SxS). Random actions from a fixed seed; episodes reset when they end.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
import warnings

os.environ.setdefault("MUJOCO_GL", "egl")
warnings.filterwarnings("ignore")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import csot_bench  # noqa: E402, F401

CASES = (("metaworld", "push-v3", "CSOT/MetaWorld-Scene-v0"), ("metaworld", "pick-place-v3", "CSOT/MetaWorld-Scene-v0"),
         ("fetch", "push", "CSOT/Fetch-Scene-v0"), ("fetch", "pick-and-place", "CSOT/Fetch-Scene-v0"))
FETCH_IDS = {"push": "FetchPush-v4", "pick-and-place": "FetchPickAndPlace-v4", "reach": "FetchReach-v4", "slide": "FetchSlide-v4"}


def _native(sim: str, task: str, size: int):
    if sim == "metaworld":
        from metaworld.env_dict import ALL_V3_ENVIRONMENTS_GOAL_OBSERVABLE

        env = ALL_V3_ENVIRONMENTS_GOAL_OBSERVABLE[f"{task}-goal-observable"](seed=0, render_mode="rgb_array")
        env.mujoco_renderer.width = env.mujoco_renderer.height = size
        env.width = env.height = size
        return env
    import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
    return gym.make(FETCH_IDS[task], render_mode="rgb_array", width=size, height=size).unwrapped


def _rate(env, steps: int, render: bool = False) -> float:
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    t0, n = time.perf_counter(), 0
    while n < steps:
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        if render:
            env.render()
        n += 1
        if terminated or truncated:
            env.reset()
    return n / (time.perf_counter() - t0)


def _render_rate(env, frames: int) -> float:
    env.reset(seed=0)
    env.render()
    t0 = time.perf_counter()
    for _ in range(frames):
        env.render()
    return frames / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--size", type=int, default=128)
    args = parser.parse_args()
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, MUJOCO_GL={os.environ['MUJOCO_GL']}, "
          f"{args.steps} steps, {args.size}x{args.size} images")
    cols = ("native step/s", "native render/s", "CSOT step/s (state)", "CSOT render/s", "CSOT step/s (2 cams+masks)")
    print(f"| {'task':22s} | " + " | ".join(cols) + " |")
    print("|" + "-" * 24 + "|" + "|".join("-" * (len(c) + 2) for c in cols) + "|")
    for sim, task, env_id in CASES:
        native = _native(sim, task, args.size)
        n_step, n_render = _rate(native, args.steps), _render_rate(native, args.steps // 3)
        native.close()
        state = gym.make(env_id, task=task, split="test", level=3, obs_mode="state").unwrapped
        c_step = _rate(state, args.steps)
        state.close()
        full = gym.make(env_id, task=task, split="test", level=3, image_size=args.size, render_mode="rgb_array").unwrapped
        c_render = _render_rate(full, args.steps // 3)
        c_full = _rate(full, args.steps // 3)
        full.close()
        values = (n_step, n_render, c_step, c_render, c_full)
        print(f"| {sim + ' ' + task:22s} | " + " | ".join(f"{v:{len(c)}.0f}" for v, c in zip(values, cols)) + " |")


if __name__ == "__main__":
    main()
