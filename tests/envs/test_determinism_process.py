"""The step is a function of (episode, state, action) alone: the same bits whatever the BLAS thread count, the
process, or what the process simulated and rendered before; `set_state` continues a trajectory exactly."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import csot_bench  # noqa: F401  (registers the env ids)

ROOT = Path(__file__).resolve().parents[2]
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

CHILD = r"""
import hashlib, json, sys
import numpy as np, gymnasium as gym
import csot_bench  # noqa: F401
from csot_bench.experts.collect import DemoCollector

def update(h, obs):
    for k in sorted(obs) if isinstance(obs, dict) else [None]:
        v = obs if k is None else obs[k]
        h.update(v.encode() if isinstance(v, str) else np.ascontiguousarray(v).tobytes())

before = json.loads(sys.argv[1])
out = {}
env = gym.make("CSOT/Scene-v0", split="test", obs_mode="rgb", image_size=32, task="lift").unwrapped
for seed in before:  # other episodes (other models) simulated and rendered first
    env.reset(seed=seed)
    for a in np.random.default_rng(seed).uniform(-1, 1, (5, 7)):
        env.step(a)
h = hashlib.sha256()
obs, _ = env.reset(seed=3)
for a in np.random.default_rng(0).uniform(-1, 1, (30, 7)):
    obs, reward, terminated, truncated, info = env.step(a)
    update(h, obs)
    h.update(env.get_state().tobytes())
out["rgb"] = h.hexdigest()
env = gym.make("CSOT/Scene-v0", obs_mode="state", task="lift").unwrapped
h = hashlib.sha256()
env.reset(seed=3)
for a in np.random.default_rng(0).uniform(-1, 1, (50, 7)):
    update(h, env.step(a)[0])
out["state"] = h.hexdigest()
demo = DemoCollector("CSOT/Scene-v0", {"obs_mode": "rgb", "image_size": 32}).collect("reach", 0)
h = hashlib.sha256(demo.actions.tobytes())
h.update(demo.states.tobytes())
update(h, demo.obs)
out["expert"], out["expert_success"] = h.hexdigest(), demo.success
print(json.dumps(out))
"""


def _child_env(threads: str | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    if threads is not None:
        env.update(dict.fromkeys(THREAD_VARS, threads))
    return env


def _run_child(threads: str | None, before: list[int]) -> dict:
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, json.dumps(before)],
        env=_child_env(threads),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def runs() -> dict[str, dict]:
    return {
        "1 thread": _run_child("1", []),
        "2 threads": _run_child("2", []),
        "default threads, after other episodes": _run_child(None, [7, 11]),
    }


def test_blas_thread_count_changes_no_bit(runs):
    one, two = runs["1 thread"], runs["2 threads"]
    assert one["expert_success"]
    for key in ("state", "rgb", "expert"):
        assert one[key] == two[key], f"{key} trajectory differs between 1 and 2 BLAS threads"


def test_an_episode_rendered_after_others_equals_it_rendered_first_in_a_new_process(runs):
    first, later = runs["1 thread"], runs["default threads, after other episodes"]
    assert first == later


def _pair(env_id: str, **kwargs):
    a = gym.make(env_id, obs_mode="state", **kwargs).unwrapped
    b = gym.make(env_id, obs_mode="state", **kwargs).unwrapped
    return a, b


def test_set_state_continues_bit_for_bit_through_truncation():
    a, b = _pair("CSOT/Scene-v0", task="lift")
    a.reset(seed=3)
    limit = a.episode.max_steps
    actions = np.random.default_rng(0).uniform(-1, 1, (limit, 7))
    for t in range(limit - 10):
        a.step(actions[t])
    state = a.get_state()
    b.reset(options={"episode": a.episode.to_dict()})
    b.set_state(state)
    assert np.array_equal(b.get_state(), state)
    for t in range(limit - 10, limit + 10):
        ra, rb = a.step(actions[t % limit]), b.step(actions[t % limit])
        assert np.array_equal(ra[0], rb[0]), f"observations differ {t + 1 - (limit - 10)} steps after set_state"
        assert ra[1:4] == rb[1:4] and ra[4]["step"] == rb[4]["step"]
        assert np.array_equal(a.get_state(), b.get_state())
        if ra[2] or ra[3]:
            break
    assert ra[3] and ra[4]["step"] == limit, "both copies truncate at the episode's step limit"


def test_set_state_continues_an_expert_grasp_bit_for_bit():
    """In contact the solver's warm start matters: restoring the physics state alone drifts by ~1e-4."""
    from csot_bench.experts.scripted import EXPERTS

    a, b = _pair("CSOT/Scene-v0", task="lift")
    a.reset(seed=3)
    expert, actions = EXPERTS["lift"](np.random.default_rng(0)), []
    for _ in range(a.episode.max_steps):
        actions.append(expert.act(a.view, a.episode))
        if any(a.step(actions[-1])[2:4]):
            break
    assert len(actions) > 30
    a.reset(seed=3)
    k = 2 * len(actions) // 3  # the fingers hold the object
    for t in range(k):
        a.step(actions[t])
    b.reset(options={"episode": a.episode.to_dict()})
    b.set_state(a.get_state())
    for t in range(k, len(actions)):
        ra, rb = a.step(actions[t]), b.step(actions[t])
        assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4], f"differs {t + 1 - k} steps after set_state"
    assert ra[2], "the continued copy succeeds with the original"


def test_state_layout_starts_with_mujoco_full_physics_and_ends_with_the_step_count():
    env = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    env.reset(seed=1)
    for _ in range(3):
        env.step(np.zeros(7))
    state, layout = env.get_state(), env.state_layout()
    assert list(layout) == ["physics", "user", "warmstart", "extra", "step"]
    assert layout["step"].stop == state.size and state[layout["step"]][0] == 3
    assert np.array_equal(state[layout["physics"]], env.get_state(mujoco.mjtState.mjSTATE_FULLPHYSICS))
    assert np.array_equal(state[layout["warmstart"]], env.data.qacc_warmstart)
    with pytest.raises(ValueError, match="shape"):
        env.set_state(state[:-1])


def test_demos_generated_by_single_threaded_workers_replay_exactly_with_default_threads(tmp_path):
    from csot_bench.data.generate import generate
    from csot_bench.data.generate_config import GenerateConfig

    out = str(tmp_path / "demos.hdf5")
    saved = {k: os.environ.get(k) for k in (*THREAD_VARS, "LP_NUM_THREADS")}
    try:
        cfg = GenerateConfig(
            suite="scene",
            split="train",
            episodes_per_task=1,
            out=out,
            workers=2,
            image_size=32,
            tasks=("reach", "lift"),
        )
        summary = generate(cfg, progress=False)
    finally:  # the generator sets single-thread defaults for its workers in this process's environment
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    assert all(s["successes"] == 1 for s in summary.values())
    proc = subprocess.run(
        [sys.executable, "-m", "csot_bench.data.replay", out, "--atol", "0"],
        env=_child_env(None),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
    assert "2/2 demos reproduced within atol=0" in proc.stdout
