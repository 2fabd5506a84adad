"""Worker processes of `csot-generate` and the scheduler that feeds them attempts.

Each worker builds one collector (one env) in its initializer and reuses it for all its attempts; it writes
its attempts' part files itself, so no frames travel between processes.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib
import json
import logging
import multiprocessing
import os
import threading
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from csot_bench.data import schema, staging, writer
from csot_bench.parallel import single_threaded_children

if TYPE_CHECKING:
    from csot_bench.data.generate_config import GenerateConfig

logger = logging.getLogger(__name__)

_MAX_IN_FLIGHT_PER_WORKER = 2

_collector: Any = None
_parts_dir: str | None = None


def load_collector_class(spec: str) -> type:
    """Import `module:Class`."""
    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(module), name)


def canonical_spec(spec: Any, task: str) -> str:
    """The episode spec as a JSON object string, whether the collector gave a dict or a JSON string.

    Raises:
        ValueError: if it is neither a dict nor a JSON string of one.
    """
    value = json.loads(spec) if isinstance(spec, str) else spec
    if not isinstance(value, dict):
        raise ValueError(f"episode_spec of a {task} demo must be a dict or its JSON, got {type(spec).__name__}")
    return json.dumps(value, sort_keys=True)


def init_worker(collector_spec: str, env_id: str, env_kwargs: dict, parts_dir: str, watch_parent: bool) -> None:
    """Build this process's collector (pool initializer); exit if the parent dies."""
    global _collector, _parts_dir
    os.environ.setdefault("MUJOCO_GL", "egl")
    # One rasteriser thread per worker: K workers x llvmpipe's default of one thread per core oversubscribes
    # the CPU (measured here: one process renders 48 frames/s with 1 thread, 35 with the default).
    os.environ.setdefault("LP_NUM_THREADS", "1")
    if watch_parent:
        parent = os.getppid()

        def _watch() -> None:
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)  # the generator was killed: stop rather than keep writing into its staging folder

        threading.Thread(target=_watch, daemon=True).start()
    _collector = load_collector_class(collector_spec)(env_id, env_kwargs)
    _parts_dir = parts_dir


def close_worker() -> None:
    """Close the collector of an in-process run."""
    global _collector
    if _collector is not None:
        _collector.close()
        _collector = None


def run_attempt(task: str, attempt: int, seed: int) -> dict[str, Any]:
    """Run one expert episode and record it in the staging folder (called in a worker).

    Returns:
        `{"task", "attempt", "success", "frames", "failure"}`.

    Raises:
        writer.DiskFullError: if the part cannot be written for lack of space.
    """
    assert _collector is not None and _parts_dir is not None, "init_worker was not called"
    try:
        demo = _collector.collect(task, seed)
        success, failure = bool(demo.success), (None if demo.success else demo.attrs.get("failure"))
    except Exception as exc:  # an expert or env error is a failed attempt, recorded with its reason
        logger.warning("%s attempt %d (seed %d) raised %r", task, attempt, seed, exc)
        demo, success, failure = None, False, f"{staging.ERROR_PREFIX}{type(exc).__name__}: {exc}"
    path = staging.part_path(_parts_dir, task, attempt, success)
    if success:
        attrs = {**demo.attrs, schema.ATTR_TASK: task, schema.ATTR_SEED: seed, schema.ATTR_ATTEMPT: attempt}
        attrs.pop("failure", None)
        attrs[schema.ATTR_EPISODE_SPEC] = canonical_spec(attrs.get(schema.ATTR_EPISODE_SPEC), task)
        raw = (
            demo.actions.nbytes + demo.states.nbytes + sum(v.nbytes for v in demo.obs.values() if hasattr(v, "nbytes"))
        )
        writer.ensure_space(_parts_dir, raw, os.path.basename(path))  # upper bound: compression only shrinks
        with writer.atomic_h5(path) as f:
            writer.write_demo(f, demo.obs, demo.actions, demo.states, demo.rewards, demo.dones, attrs)
        frames = len(demo.actions)
    else:
        frames = 0 if demo is None else len(demo.actions)
        record = {"task": task, "attempt": attempt, "seed": seed, "failure": failure or "unknown", "steps": frames}
        writer.atomic_write_text(path, json.dumps(record))
    return {"task": task, "attempt": attempt, "success": success, "frames": frames, "failure": failure}


def run_attempts(
    cfg: GenerateConfig,
    tasks: Sequence[str],
    parts_dir: str,
    done: dict[str, dict[int, staging.Attempt]],
    progress: bool,
) -> dict[str, list[int] | None]:
    """Run attempts until each task's selection is determined (or its budget is spent).

    Args:
        cfg: Run configuration.
        tasks: Task names.
        parts_dir: Staging folder.
        done: Finished attempts (updated in place as attempts finish).
        progress: Show a progress bar.

    Returns:
        Task -> selected attempt indices (first N successes in attempt order), or None if the budget ran out.
    """
    from tqdm import tqdm

    n = cfg.episodes_per_task
    for task in tasks:
        done.setdefault(task, {})
    running: dict[str, set[int]] = {t: set() for t in tasks}
    selected: dict[str, list[int] | None] = {}
    capacity = max(1, cfg.workers) * _MAX_IN_FLIGHT_PER_WORKER
    init_args = (cfg.collector, cfg.env_id, cfg.env_kwargs, parts_dir)
    if cfg.workers == 0:
        init_worker(*init_args, watch_parent=False)
        pool: cf.Executor = _InlineExecutor()
    else:
        single_threaded_children()
        pool = cf.ProcessPoolExecutor(
            cfg.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=init_worker,
            initargs=(*init_args, True),
        )
    kept = sum(min(n, sum(r.success for r in done[t].values())) for t in tasks)
    bar = tqdm(total=n * len(tasks), initial=kept, unit="demo", disable=not progress, dynamic_ncols=True)
    failed = sum(not r.success for t in tasks for r in done[t].values())
    frames, start = 0, time.monotonic()
    pending: dict[cf.Future, tuple[str, int]] = {}
    try:
        while True:
            for task in tasks:
                if task in selected:
                    continue
                launch, sel = staging.plan_task(done[task], running[task], n, cfg.max_attempts)
                if sel is not None or (not launch and not running[task]):
                    selected[task] = sel
                    continue
                for attempt in launch:
                    if len(pending) >= capacity:
                        break
                    seed = staging.episode_seed(cfg.seed, task, attempt)
                    pending[pool.submit(run_attempt, task, attempt, seed)] = (task, attempt)
                    running[task].add(attempt)
            if not pending:
                break
            finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                task, attempt = pending.pop(fut)
                running[task].discard(attempt)
                res = fut.result()  # re-raises DiskFullError and worker crashes
                path = staging.part_path(parts_dir, task, attempt, res["success"])
                done[task][attempt] = staging.Attempt(
                    task, attempt, res["success"], path, res["failure"], res["frames"]
                )
                frames += res["frames"]
                if res["success"]:
                    if sum(r.success for r in done[task].values()) <= n:
                        bar.update(1)
                else:
                    failed += 1
                bar.set_postfix(failed=failed, fps=f"{frames / max(time.monotonic() - start, 1e-9):.1f}")
    finally:
        bar.close()
        for fut in pending:
            fut.cancel()
        if cfg.workers == 0:
            close_worker()
        else:
            pool.shutdown(wait=True, cancel_futures=True)
    return {t: selected.get(t) for t in tasks}


class _InlineExecutor(cf.Executor):
    """Runs submitted calls immediately in this process (`--workers 0`)."""

    def submit(self, fn, /, *args, **kwargs):
        """Run `fn` now; its result or exception is in the returned future."""
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:
            fut.set_exception(exc)
        return fut
