"""CSOT-Bench env speed beside robosuite's Lift, measured in one run on this machine.

    MUJOCO_GL=egl .venv/bin/python benchmarks/env_speed.py [--steps 2000] [--render-steps 200] [--resets 30]

Prints step rates without rendering (and the fraction of the MuJoCo floor: the raw mj_step rate of the same scene
divided by the substeps per env step), with the two default cameras at 128² (RGB + masks; robosuite: RGB + instance
segmentation), and reset times including scene reconfiguration (robosuite: hard reset), with each ratio.
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import csot_bench  # noqa: E402, F401
from csot_bench.sim.scene import SUBSTEPS  # noqa: E402


def csot_step_rate(obs_mode: str, steps: int, seed: int = 0) -> float:
    env = gym.make("CSOT/Scene-v0", obs_mode=obs_mode).unwrapped
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    actions = rng.uniform(-1, 1, (steps, 7)).astype(np.float32)
    elapsed = 0.0
    for a in actions:
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(a)
        elapsed += time.perf_counter() - t0
        if terminated or truncated:
            env.reset()
    env.close()
    return steps / elapsed


def mujoco_floor(steps: int, seed: int = 0) -> float:
    """Raw mj_step rate of the same scene under the same random actions, divided by the substeps per env step."""
    env = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    env.reset(seed=seed)
    m, d = env.scene.model, env.data
    rng = np.random.default_rng(seed)
    n = steps * SUBSTEPS
    elapsed = 0.0
    for k in range(steps):
        env.controller.apply(d, rng.uniform(-1, 1, 7))
        t0 = time.perf_counter()
        for _ in range(SUBSTEPS):
            mujoco.mj_step(m, d)
        elapsed += time.perf_counter() - t0
        if not np.isfinite(d.qpos).all():
            env.reset(seed=seed + k)
            m, d = env.scene.model, env.data
    env.close()
    return n / elapsed / SUBSTEPS


def csot_reset_times(resets: int) -> np.ndarray:
    env = gym.make("CSOT/Scene-v0").unwrapped  # rendering on: the first frame is part of a reset
    env.reset(seed=0)
    times = []
    for s in range(1, resets + 1):
        t0 = time.perf_counter()
        env.reset(seed=s)
        times.append(time.perf_counter() - t0)
    env.close()
    return np.asarray(times)


def robosuite_rates(steps: int, render_steps: int, resets: int) -> dict[str, float]:
    logging.getLogger("robosuite_logs").setLevel(logging.ERROR)
    import robosuite

    out = {}
    env = robosuite.make("Lift", robots="Panda", has_renderer=False, has_offscreen_renderer=False,
                         use_camera_obs=False, control_freq=20)
    env.reset()
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(rng.uniform(-1, 1, env.action_dim))
    out["step"] = steps / (time.perf_counter() - t0)
    env.close()
    env = robosuite.make("Lift", robots="Panda", has_renderer=False, has_offscreen_renderer=True, use_camera_obs=True,
                         camera_names=["agentview", "robot0_eye_in_hand"], camera_heights=128, camera_widths=128,
                         camera_segmentations="instance", control_freq=20, hard_reset=True)
    env.reset()
    t0 = time.perf_counter()
    for _ in range(render_steps):
        env.step(rng.uniform(-1, 1, env.action_dim))
    out["render_step"] = render_steps / (time.perf_counter() - t0)
    times = []
    for _ in range(resets):
        t0 = time.perf_counter()
        env.reset()
        times.append(time.perf_counter() - t0)
    out["reset_median"] = float(np.median(times))
    env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--render-steps", type=int, default=200)
    parser.add_argument("--resets", type=int, default=30)
    parser.add_argument("--robosuite-resets", type=int, default=5)
    args = parser.parse_args()

    csot_step = csot_step_rate("state", args.steps)
    floor = mujoco_floor(args.steps)
    csot_render = csot_step_rate("rgb", args.render_steps)
    resets = csot_reset_times(args.resets)
    rs = robosuite_rates(min(args.steps, 600), max(args.render_steps // 4, 20), args.robosuite_resets)

    print(f"machine: {platform.machine()} {os.cpu_count()} CPUs, {platform.python_implementation()} {platform.python_version()}, "
          f"mujoco {mujoco.__version__}, MUJOCO_GL={os.environ['MUJOCO_GL']}")
    print(f"{'measure':48s} {'CSOT/Scene-v0':>14s} {'reference':>14s} {'ratio':>8s}  goal")
    print(f"{'env.step() without rendering (steps/s)':48s} {csot_step:14.1f} {rs['step']:14.1f} {csot_step / rs['step']:7.2f}x  >= 5x robosuite Lift")
    print(f"{'  fraction of the MuJoCo floor':48s} {csot_step:14.1f} {floor:14.1f} {csot_step / floor:7.2f}   (floor = mj_step rate / {SUBSTEPS} substeps)")
    print(f"{'env.step() 2 cameras 128² RGB+masks (steps/s)':48s} {csot_render:14.1f} {rs['render_step']:14.1f} {csot_render / rs['render_step']:7.2f}x  >= 4x robosuite Lift")
    print(f"{'reset() incl. reconfiguration, median (s)':48s} {np.median(resets):14.3f} {rs['reset_median']:14.3f} {rs['reset_median'] / np.median(resets):7.2f}x  <= 0.3 s")
    print(f"{'  reset() p90 / max (s)':48s} {np.percentile(resets, 90):14.3f} {resets.max():14.3f}")


if __name__ == "__main__":
    main()
