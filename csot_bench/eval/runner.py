"""`run_eval(cfg)`: play the selected episodes in `cfg.num_envs` processes, writing each result as it finishes.

The parent process alone writes `results.jsonl` (workers return records), so a kill at any moment loses at most
the episodes in flight; running the same command again skips every finished id. A resume whose result-relevant
configuration differs from the saved `config.json` is refused with the differing fields named.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import logging
import multiprocessing as mp
import os
from typing import Any

from tqdm import tqdm

from csot_bench.agents import make_agent
from csot_bench.eval.config import EvalConfig, load_config, save_config
from csot_bench.eval.results import CONFIG_FILE, RESULTS_FILE, ResultsWriter, read_results
from csot_bench.eval.selection import EpisodeRef, list_checksums, select_episodes
from csot_bench.eval.worker import EpisodeRunner, init_worker, run_in_worker
from csot_bench.parallel import single_threaded_children

log = logging.getLogger(__name__)

WEIGHT_SUFFIXES = (".safetensors", ".pt", ".pth", ".bin", ".ckpt", ".npz", ".npy", ".h5", ".onnx", ".json")
"""Files hashed as a checkpoint's: weights, and the JSON beside them (config, normalisation statistics), which
decide what the weights do (e.g. how many actions of a chunk run before re-planning)."""


class ConfigMismatchError(ValueError):
    """The output directory holds a run with a different configuration."""


def checkpoint_hash(path: str | None) -> str | None:
    """sha256 over the checkpoint's weight and JSON files (relative name and bytes, sorted); all files if none
    match."""
    if path is None:
        return None
    if os.path.isfile(path):
        files = [(os.path.basename(path), path)]
    else:
        files = sorted(
            (os.path.relpath(os.path.join(d, f), path), os.path.join(d, f))
            for d, _, names in os.walk(path)
            for f in names
        )
        weights = [x for x in files if x[0].endswith(WEIGHT_SUFFIXES)]
        files = weights or files
    h = hashlib.sha256()
    for rel, full in files:
        h.update(rel.encode() + b"\0")
        with open(full, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()


def prepare_out(cfg: EvalConfig) -> None:
    """Create the output directory, or check that its saved config matches `cfg` (a resume)."""
    os.makedirs(cfg.out, exist_ok=True)
    path = os.path.join(cfg.out, CONFIG_FILE)
    if os.path.exists(path):
        diffs = cfg.differences(load_config(path))
        if diffs:
            raise ConfigMismatchError(
                f"{cfg.out} holds a run with another configuration; use a new --out or the "
                f"same arguments. Differences: " + "; ".join(diffs)
            )
    save_config(cfg, path)


PROVENANCE_FILE = "provenance.json"


def _write_provenance(out: str, access: dict[str, Any]) -> None:
    """Commit, package version, hardware and the agent's access record (`submit.agent_access`: the observation
    keys the harness hands it, masks or not, state or not) when the run first started, kept across resumes; a
    resume whose agent is granted other access is refused."""
    from csot_bench.eval.submit import provenance

    path = os.path.join(out, PROVENANCE_FILE)
    if os.path.exists(path):
        with open(path) as f:
            prov = json.load(f)
        before = prov.get("agent_access")
        if before is None:  # a run started by an older csot-eval: record the access now
            prov["agent_access"] = access
        elif before != access:
            raise ConfigMismatchError(
                f"{out} holds a run whose agent was granted other observation access: {before} (existing) != "
                f"{access} (now); use a new --out"
            )
        else:
            return
    else:
        prov = provenance(access)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(prov, f, indent=1)
    os.replace(tmp, path)


def video_ids(cfg: EvalConfig) -> set[str]:
    """Ids of the episodes filmed with `--video`: the first `video_episodes` of each list's selection (before
    sharding, so the same episodes are filmed however the run is split)."""
    if not cfg.video:
        return set()
    per_list: dict[str, list[str]] = {}
    for ref in select_episodes(cfg.suite, cfg.split, cfg.episodes, (0, 1)):
        per_list.setdefault(ref.list_name, []).append(ref.id)
    return {i for ids in per_list.values() for i in ids[: cfg.video_episodes]}


def video_path(cfg: EvalConfig, ref: EpisodeRef, filmed: set[str]) -> str | None:
    if ref.id not in filmed:
        return None
    os.makedirs(os.path.join(cfg.out, "videos"), exist_ok=True)
    return os.path.join(cfg.out, "videos", f"{ref.list_name}_{ref.index:04d}.mp4")


def run_eval(cfg: EvalConfig, agent: Any = None) -> list[dict[str, Any]]:
    """Run (or resume) the evaluation; returns every record of the selection, in selection order.

    `agent` (an instance) is for in-process runs (`num_envs == 1`) of agents that are not in the registry.
    """
    if cfg.checkpoint is not None and cfg.checkpoint_hash is None:
        cfg.checkpoint_hash = checkpoint_hash(cfg.checkpoint)
    if not cfg.list_checksums:
        cfg.list_checksums = list_checksums(cfg.suite, cfg.split)
    if agent is None:  # fail here, clearly, before any worker starts (unknown name, missing checkpoint)
        agent = make_agent(cfg.agent, cfg.checkpoint, **cfg.agent_kwargs)
    elif cfg.num_envs > 1:
        raise ValueError("an agent instance can only be evaluated in-process (num_envs=1)")
    if cfg.checkpoint is None and cfg.checkpoint_hash is None and getattr(agent, "checkpoint", None):
        cfg.checkpoint_hash = checkpoint_hash(agent.checkpoint)  # weights the agent ships with
    from csot_bench.eval.submit import agent_access

    access = agent_access(agent, cfg.agent, cfg.cameras)
    prepare_out(cfg)
    _write_provenance(cfg.out, access)
    refs = select_episodes(cfg.suite, cfg.split, cfg.episodes, cfg.shard)
    if list_checksums(cfg.suite, cfg.split) != cfg.list_checksums:
        raise ConfigMismatchError("the episode lists changed while the run started; run it again")
    results_path = os.path.join(cfg.out, RESULTS_FILE)
    done = {r["id"]: r for r in read_results(results_path, repair=True)}
    todo = [r for r in refs if r.id not in done]
    filmed = video_ids(cfg)
    log.info(
        "%d episodes selected, %d already done, %d to run with %d process(es)",
        len(refs),
        len(refs) - len(todo),
        len(todo),
        cfg.num_envs,
    )
    bar = tqdm(
        total=len(refs),
        initial=len(refs) - len(todo),
        desc=f"csot-eval {cfg.agent}",
        unit="ep",
        disable=not cfg.progress,
        dynamic_ncols=True,
    )
    successes = sum(r["success"] for r in done.values())
    with ResultsWriter(results_path) as writer:

        def finish(rec: dict[str, Any]) -> None:
            nonlocal successes
            writer.write(rec)
            done[rec["id"]] = rec
            successes += bool(rec["success"])
            bar.update(1)
            bar.set_postfix(
                success=f"{successes / max(len(done), 1):.1%}", errors=sum(bool(r.get("error")) for r in done.values())
            )

        if cfg.num_envs == 1 or len(todo) <= 1:
            runner = EpisodeRunner(cfg, agent)
            try:
                for ref in todo:
                    finish(runner.run(ref, video_path(cfg, ref, filmed)))
            finally:
                runner.close()
        else:
            _run_pool(cfg, todo, finish, filmed)
    bar.close()
    return [done[r.id] for r in refs]


def _run_pool(cfg: EvalConfig, todo: list[EpisodeRef], finish, filmed: set[str]) -> None:
    single_threaded_children()
    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    if method == "forkserver":  # workers fork from a server that has imported mujoco, gymnasium and the harness
        ctx.set_forkserver_preload(["csot_bench.eval.worker"])
    workers = min(cfg.num_envs, len(todo))
    pool = cf.ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=init_worker, initargs=(cfg.to_dict(), os.getpid())
    )
    try:
        futures = {pool.submit(run_in_worker, ref, video_path(cfg, ref, filmed)): ref for ref in todo}
        for fut in cf.as_completed(futures):
            finish(fut.result())
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
