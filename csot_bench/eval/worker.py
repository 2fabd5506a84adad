"""One episode in a worker process: the env and the agent are built once per process and reused.

The protocol lives here: a non-privileged agent never sees a `<cam>_mask` key, nor the simulator state vector
(for obs_mode "state" it gets only proprioception and the instruction); only a privileged agent is bound to
the simulator (`agent.bind(env.unwrapped)`). An exception in the agent (or the env) ends that episode as a
failure with the error recorded; the worker goes on with the next episode.
"""

from __future__ import annotations

import logging
import os
import threading
import time
import traceback
import zlib
from typing import Any

import numpy as np

import csot_bench  # noqa: F401  (registers the env ids)
from csot_bench.agents import make_agent
from csot_bench.eval.config import EvalConfig
from csot_bench.eval.selection import EpisodeRef
from csot_bench.labels import ACTION_DIM, PROPRIO_DIM
from csot_bench.suites import get_suite
from csot_bench.wrappers.drop_masks import without_masks

log = logging.getLogger(__name__)


def agent_view(obs: Any, privileged: bool, obs_mode: str) -> Any:
    """What the agent is allowed to see of the env's observation `obs` (non-privileged agents: no `<cam>_mask`
    key, the rule of `csot_bench.wrappers.DropMasks`)."""
    if privileged:
        return obs
    if obs_mode == "state":  # flat privileged vector: keep proprioception only
        return {"proprio": np.asarray(obs[:PROPRIO_DIM], dtype=np.float32)}
    return without_masks(obs)


def episode_seed(seed: int, list_name: str, index: int) -> list[int]:
    """The agent's seed for one episode: independent of sharding and of which worker plays it."""
    return [int(seed), zlib.crc32(list_name.encode()), int(index)]


class EpisodeRunner:
    """Holds one env and one agent; `run(ref)` plays a listed episode and returns its JSONL record."""

    def __init__(self, cfg: EvalConfig, agent=None):
        self.cfg = cfg
        self.agent = agent if agent is not None else make_agent(cfg.agent, cfg.checkpoint, **cfg.agent_kwargs)
        self.privileged = bool(getattr(self.agent, "privileged", False))
        self.obs_mode = self.agent.obs_mode
        self.envs: dict = {}

    def _env_for(self, ref: EpisodeRef):
        """One core env for every core episode (a listed spec rebuilds its episode whatever the env's suite), and
        one env per (suite, split) of the external suites, whose action sizes the agent must fit."""
        suite = get_suite(ref.suite)
        key = (ref.suite, ref.split) if suite.external else "core"
        if key not in self.envs:
            kwargs = dict(
                obs_mode=self.obs_mode,
                image_size=self.cfg.image_size,
                cameras=list(self.cfg.cameras),
                render_mode="rgb_array" if self.cfg.video else None,
            )
            if key == "core":
                self.envs[key] = get_suite("scene").make("train", **kwargs)
            else:
                dim = getattr(self.agent, "action_dim", ACTION_DIM)
                suite.check_action_fit(dim if dim is not None else suite.action_dim)
                self.envs[key] = suite.make(ref.split, **kwargs)
        env = self.envs[key]
        if getattr(self.agent, "action_dim", ACTION_DIM) is None:  # adapts to any action space (random)
            self.agent.action_size = int(env.action_space.shape[0])
        return env

    def run(self, ref: EpisodeRef, video_path: str | None = None) -> dict[str, Any]:
        env = self._env_for(ref)
        spec = ref.spec
        record: dict[str, Any] = {
            "id": ref.id,
            "list": ref.list_name,
            "index": ref.index,
            "suite": ref.suite,
            "split": ref.split,
            "level": ref.level,
            "task": spec.task,
            "instruction": spec.instruction,
            "episode_seed": spec.seed,
            "agent": self.cfg.agent,
            "agent_version": str(getattr(self.agent, "version", "unknown")),
            "privileged": self.privileged,
            "seed": self.cfg.seed,
            "success": False,
            "steps": 0,
            "max_steps": spec.max_steps,
            "error": None,
        }
        frames: list[np.ndarray] = []
        t_start, cpu_start = time.perf_counter(), time.process_time()
        agent_time = 0.0
        info: dict[str, Any] = {}
        stage = "env.reset"
        try:
            obs, info = env.reset(options={"episode": spec})
            record["factors"] = info["factors"]
            stage = "agent.reset"
            if hasattr(self.agent, "seed"):
                self.agent.seed(episode_seed(self.cfg.seed, ref.list_name, ref.index))
            self.agent.reset()
            if self.privileged:
                self.agent.bind(env.unwrapped)
            for _ in range(spec.max_steps):
                if video_path is not None:
                    frames.append(_frame(env, obs))
                stage = "agent.act"
                t0 = time.perf_counter()
                action = self.agent.act(agent_view(obs, self.privileged, self.obs_mode))
                agent_time += time.perf_counter() - t0
                stage = "env.step"
                obs, _, terminated, truncated, info = env.step(action)
                record["steps"] += 1
                if terminated or truncated:
                    break
            record["success"] = bool(info.get("success", False))
            if info.get("physics_unstable"):
                record["physics_unstable"] = True
        except Exception as exc:  # the run goes on; the episode counts as a failure
            record["success"] = False
            record["error"] = f"{stage}: {type(exc).__name__}: {exc}"
            record["traceback"] = traceback.format_exc(limit=8)
            record.setdefault("factors", info.get("factors", {}))
            log.warning("episode %s failed in %s: %r", ref.id, stage, exc)
            if stage.startswith("env"):
                self.close()  # rebuild the env for the next episode
        record["wall_time_s"] = time.perf_counter() - t_start
        record["cpu_time_s"] = time.process_time() - cpu_start
        record["agent_time_s"] = agent_time
        if video_path is not None and frames:
            from csot_bench.eval.video import write_video

            try:
                write_video(video_path, frames, spec.instruction, record["success"])
                record["video"] = os.path.basename(video_path)
            except Exception as exc:  # a video is a by-product: never fail the episode for it
                log.warning("video of %s not written: %r", ref.id, exc)
        return record

    def close(self) -> None:
        for env in self.envs.values():
            env.close()
        self.envs = {}


def _frame(env, obs: Any) -> np.ndarray:
    """agentview (+ wrist if rendered) side by side."""
    views = []
    if isinstance(obs, dict) and "agentview_rgb" in obs:
        views.append(obs["agentview_rgb"])
    else:
        views.append(env.unwrapped.render())
    if isinstance(obs, dict) and "wrist_rgb" in obs:
        views.append(obs["wrist_rgb"])
    return np.concatenate(views, axis=1)


# --- process-pool entry points (module level, so spawn/forkserver can pickle them) ---------------------------
_RUNNER: EpisodeRunner | None = None


def init_worker(cfg_dict: dict[str, Any], parent_pid: int | None = None) -> None:
    global _RUNNER
    os.environ.setdefault("MUJOCO_GL", "egl")
    # one llvmpipe render thread per worker: K workers then use K cores (measured with benchmarks/eval_speed.py,
    # 128 px RGB, 20 episodes: 2 workers 2,870 -> 3,648 episodes/h; 1 process unchanged at ~2,150)
    os.environ.setdefault("LP_NUM_THREADS", "1")
    if parent_pid is not None:
        threading.Thread(target=_exit_with_parent, args=(parent_pid,), daemon=True).start()
    _RUNNER = EpisodeRunner(EvalConfig.from_dict(cfg_dict))


def _exit_with_parent(pid: int, period_s: float = 1.0) -> None:
    """End this worker once the evaluating process is gone (a kill -9 of it would otherwise leave workers idle
    forever: a forkserver child's parent is the server, and the pool's queues never report EOF)."""
    while True:
        time.sleep(period_s)
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            os._exit(1)
        except PermissionError:  # a reused pid of another user: the parent is gone
            os._exit(1)


def run_in_worker(ref: EpisodeRef, video_path: str | None) -> dict[str, Any]:
    assert _RUNNER is not None, "init_worker was not called"
    return _RUNNER.run(ref, video_path)
