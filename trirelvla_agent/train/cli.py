"""`csot-train`: train any agent of `trirelvla_agent.policies`: on CSOT-Bench demo files (TriRelVLA in the
stages of paper §4.2, the image baselines in one), or online from reward (the SB3 agents, on one task).

    csot-train --agent trirelvla --data demos/*.hdf5 --preset tiny --steps 20000 --output-dir runs/x
    csot-train --agent trirelvla --data ... --recipe paper --set siglip_path=... dinov2_path=... qwen3_path=...
    csot-train --agent sb3-ppo --task reach --steps 20000 --output-dir runs/ppo
    torchrun --nproc_per_node 2 -m trirelvla_agent.train.cli --agent trirelvla --data ... (data-parallel)
    csot-train --list-agents

Recipes (`trirelvla_agent.train.recipes`): `scratch` trains every module from the first step in one phase
(the agent's scratch learning rate, warm-up, cosine decay, random-shift augmentation) and is what random
backbones need; `paper` is the paper's staged freezing for pretrained backbones, with the stage defaults of the
agent config's `stage_settings` (TriRelVLA: 1e-4/64, 2e-5/32, 1e-5/32); `auto` picks `paper` exactly when a
pretrained backbone path is set or a single --stage is asked for. --lr / --batch-size override every phase's. --set FIELD=VALUE sets any field
of the agent's config.
"""

from __future__ import annotations

import argparse
import logging
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from csot_bench.cliargs import (
    ArgumentParser,
    UsageError,
    add_dataclass_arguments,
    check_fields,
    dataclass_from_args,
    parse_assignments,
    run_command,
)
from trirelvla_agent.policies.common.configuration import PolicyConfig
from trirelvla_agent.policies.factory import available_agents, get_config_class, get_policy_class
from trirelvla_agent.train.online import OnlineTrainConfig, train_online
from trirelvla_agent.train.recipes import RECIPES, phases

PROG = "csot-train"
logger = logging.getLogger(PROG)


@dataclass
class TrainRunConfig:
    """The options of one `csot-train` run."""

    agent: str = "trirelvla"
    """Agent to train (see --list-agents)."""
    data: tuple[str, ...] = field(default=(), metadata={"metavar": "PATH"})
    """Demo HDF5 files (written by csot-generate); needed by every agent that learns from demonstrations."""
    preset: str = "tiny"
    """Size preset of the agent's config (TriRelVLA: tiny, small, paper; the image baselines: tiny, small)."""
    recipe: str = field(default="auto", metadata={"choices": RECIPES})
    """Training recipe: scratch (random backbones, everything trains), paper (staged freezing), auto."""
    stage: str = field(default="all", metadata={"choices": ("1", "2", "3", "all")})
    """Training stage(s) of the paper recipe for an agent trained in stages (TriRelVLA: 1, 2, 3)."""
    steps: int = 1000
    """Optimizer steps per phase (online RL agents: environment steps)."""
    shift_pad: int = 4
    """Random-shift augmentation of the scratch recipe, in pixels (0: none)."""
    warmup_steps: int | None = None
    """Learning-rate warm-up of the scratch recipe (default: 5% of --steps, at most 500)."""
    balance: str = field(default="frames", metadata={"choices": ("frames", "tasks")})
    """How windows are drawn: uniformly over frames (a task's share grows with its demos' length), or every task
    the same share (its windows uniformly)."""
    cache_dir: str | None = field(default=None, metadata={"metavar": "DIR"})
    """Memory-mapped frame cache of the data (built on first use, reused after); None reads the HDF5 files."""
    batch_size: int | None = None
    """Global batch size (default: the stage's, from the agent config)."""
    lr: float | None = None
    """Learning rate (default: the stage's, from the agent config)."""
    output_dir: str = "runs/csot-train"
    """Checkpoints and metrics folder (one sub-folder per stage: stage<k>/, or train/)."""
    init_from: str | None = field(default=None, metadata={"metavar": "DIR"})
    """Checkpoint folder whose weights start the run."""
    resume: bool = False
    """Continue from the latest checkpoint in --output-dir."""
    seed: int = 0
    """Seed of initialisation and data order."""
    num_workers: int = 0
    """DataLoader workers."""
    log_every: int = 10
    """Steps between metric logs."""
    save_every: int = 500
    """Steps between checkpoints."""
    max_windows: int | None = None
    """Use only the first N windows of the data."""
    ablation: str | None = None
    """Named ablation of the agent's config (TriRelVLA: e.g. no_graph, basic)."""
    task: str | None = None
    """Online RL agents (sb3-*): the task to train on."""
    suite: str | None = None
    """Online RL agents (sb3-*): the suite whose train split is used."""
    set: tuple[str, ...] = field(default=(), metadata={"metavar": "FIELD=VALUE"})
    """Config overrides, values as JSON (e.g. use_bottleneck=false d_model=128)."""


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog=PROG, description=__doc__)
    p.add_argument("--list-agents", action="store_true", help="list the agents with their descriptions and exit")
    add_dataclass_arguments(p, TrainRunConfig)
    return p


def agent_config(run: TrainRunConfig) -> PolicyConfig:
    """The agent's config: its preset, then the named ablation, then the `--set` fields (each checked)."""
    config_cls = get_config_class(run.agent)
    overrides: dict[str, Any] = {}
    if run.ablation:
        if run.ablation not in config_cls.ablations:
            raise UsageError(
                f"unknown ablation {run.ablation!r} for {run.agent}; known: {sorted(config_cls.ablations)}"
            )
        overrides.update(config_cls.ablations[run.ablation])
    sets = parse_assignments(run.set, "--set")
    check_fields(config_cls, sets, "--set")
    overrides.update(sets)
    return config_cls.from_preset(run.preset, **overrides)


def train(run: TrainRunConfig) -> int:
    """Train the agent of `run`; user errors raise UsageError / ValueError (one line through `main`)."""
    policy_cls = get_policy_class(run.agent)
    if policy_cls.learns_online:  # learns from reward in the env: no demonstrations, no stages
        final = train_online(
            OnlineTrainConfig(
                agent=run.agent, task=run.task, suite=run.suite, steps=run.steps, seed=run.seed,
                output_dir=run.output_dir, set=run.set,
            )
        )  # fmt: skip
        logger.info("done: %s", final)
        sys.stdout.write(f"{final}\n")
        return 0
    config = agent_config(run)
    if not run.data:
        raise UsageError(f"--data PATH [PATH ...] is required: demo files written by csot-generate ({run.agent})")
    missing = [d for d in run.data if not Path(d).is_file()]
    if missing:
        raise UsageError(f"data files not found: {missing}")
    try:
        plan = phases(
            run.recipe, config, tuple(policy_cls.stages), run.steps, run.stage, run.shift_pad, run.warmup_steps
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from exc

    import torch

    from trirelvla_agent.data import DemoWindowDataset
    from trirelvla_agent.train.trainer import TrainConfig, dist_info, train_stage

    torch.manual_seed(run.seed)  # parameter initialisation
    policy = policy_cls(config)
    dataset = DemoWindowDataset(
        run.data,
        obs_horizon=config.obs_horizon,
        action_horizon=config.chunk_size,
        keys=policy.dataset_keys,  # available keys -> the ones this policy reads
        max_windows=run.max_windows,
        cache_dir=run.cache_dir,
    )
    policy.set_normalization(dataset.stats)
    weights = dataset.task_balanced_weights() if run.balance == "tasks" else None
    dataset = policy.training_dataset(dataset)  # e.g. CoA-VLA's affordance targets
    if run.init_from:
        policy.load_weights(run.init_from)
    rank = dist_info()[0]
    final = None
    for phase in plan:
        cfg = TrainConfig(
            output_dir=run.output_dir,
            steps=run.steps,
            batch_size=run.batch_size if run.batch_size is not None else phase.batch_size,
            lr=run.lr if run.lr is not None else phase.lr,
            weight_decay=phase.weight_decay,
            seed=run.seed,
            num_workers=run.num_workers,
            log_every=run.log_every,
            save_every=run.save_every,
            resume=run.resume,
            stage=phase.stage,
            warmup_steps=phase.warmup_steps,
            schedule=phase.schedule,
            shift_pad=phase.shift_pad,
        )
        final = train_stage(policy, dataset, cfg, weights)
    if rank == 0:
        logger.info("done: %s", final)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of `csot-train`; returns the exit status (2: a user error, printed as one line)."""
    parser = build_parser()

    def run() -> int:
        args = parser.parse_args(argv)
        logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
        if args.list_agents:
            for name, config_cls in available_agents().items():
                sys.stdout.write(f"{name:16s} {config_cls.description}\n")
            return 0
        return train(dataclass_from_args(TrainRunConfig, args))

    return run_command(PROG, run)


if __name__ == "__main__":
    raise SystemExit(main())
