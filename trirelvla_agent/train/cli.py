"""`csot-train`: train any registered agent on CSOT-Bench demo files (paper §4.2 stages for TriRelVLA).

    csot-train --agent trirelvla --data demos/*.hdf5 --preset tiny --stage all --steps 200 --output-dir runs/x
    torchrun --nproc_per_node 2 -m trirelvla_agent.train.cli --agent trirelvla --data ... (data-parallel)
    csot-train --list-agents

Stage defaults (learning rate, batch size) come from the agent config's `stage_lr` / `stage_batch_size`
(the paper's 1e-4/64, 2e-5/32, 1e-5/32); `--lr` / `--batch-size` override them for every stage.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Any

from trirelvla_agent.registry import available_agents, get_agent, make_config

logger = logging.getLogger("csot-train")


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="csot-train", description=__doc__.split("\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--list-agents", action="store_true", help="list registered agents and exit")
    p.add_argument("--agent", default="trirelvla", help="registered agent name (see --list-agents)")
    p.add_argument("--data", nargs="+", help="demo HDF5 files")
    p.add_argument("--preset", default="tiny", help="model size preset: tiny, small or paper")
    p.add_argument("--stage", default="all", choices=["1", "2", "3", "all"], help="training stage(s)")
    p.add_argument("--steps", type=int, default=1000, help="optimizer steps per stage")
    p.add_argument("--batch-size", type=int, default=None, help="global batch size (default: the stage's)")
    p.add_argument("--lr", type=float, default=None, help="learning rate (default: the stage's)")
    p.add_argument("--output-dir", default="runs/csot-train", help="checkpoints and metrics folder")
    p.add_argument("--init-from", default=None, help="checkpoint folder whose weights start the run")
    p.add_argument("--resume", action="store_true", help="continue from the latest checkpoint in --output-dir")
    p.add_argument("--seed", type=int, default=0, help="seed of initialisation and data order")
    p.add_argument("--num-workers", type=int, default=0, help="DataLoader workers")
    p.add_argument("--log-every", type=int, default=10, help="steps between metric logs")
    p.add_argument("--save-every", type=int, default=500, help="steps between checkpoints")
    p.add_argument("--max-windows", type=int, default=None, help="use only the first N windows of the data")
    p.add_argument("--ablation", default=None, help="named ablation of the agent (e.g. no_graph, basic)")
    p.add_argument("--task", default=None, help="online RL agents (sb3-*): the task to train on")
    p.add_argument("--suite", default=None, help="online RL agents (sb3-*): the suite whose train split is used")
    p.add_argument(
        "--set",
        nargs="*",
        default=[],
        metavar="FIELD=VALUE",
        help="config overrides, values as JSON (e.g. use_bottleneck=false d_model=128)",
    )
    return p


def _config(args: argparse.Namespace) -> Any:
    spec = get_agent(args.agent)
    overrides: dict[str, Any] = {}
    if args.ablation:
        table = getattr(spec.config_cls, "ablations", {})
        if args.ablation not in table:
            raise SystemExit(f"csot-train: unknown ablation {args.ablation!r} for {args.agent}; known: {sorted(table)}")
        overrides.update(table[args.ablation])
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"csot-train: --set expects FIELD=VALUE, got {item!r}")
        overrides[key] = _parse_value(value)
    return make_config(args.agent, args.preset, **overrides)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    if args.list_agents:
        for name, spec in available_agents().items():
            sys.stdout.write(f"{name:16s} {spec.description}\n")
        return 0
    if hasattr(get_agent(args.agent).config_cls, "train"):  # online RL: the agent's config trains itself in the env
        from trirelvla_agent.rl.train import main as rl_main

        rl_argv = ["--agent", args.agent, "--steps", str(args.steps), "--seed", str(args.seed), "--output-dir", args.output_dir]
        rl_argv += ["--task", args.task] if args.task else []
        rl_argv += ["--suite", args.suite] if args.suite else []
        rl_argv += ["--set", *args.set] if args.set else []
        return rl_main(rl_argv)
    if not args.data:
        raise SystemExit("csot-train: --data PATH [PATH ...] is required")
    missing = [d for d in args.data if not Path(d).is_file()]
    if missing:
        raise SystemExit(f"csot-train: data files not found: {missing}")

    import torch

    from trirelvla_agent.data import DemoWindowDataset
    from trirelvla_agent.train.checkpoint import load_policy_weights
    from trirelvla_agent.train.trainer import TrainConfig, dist_info, train_stage

    config = _config(args)
    torch.manual_seed(args.seed)  # parameter initialisation
    policy = get_agent(args.agent).policy_cls(config)
    keys = getattr(policy, "dataset_keys", None)  # available keys -> the ones this policy reads
    dataset = DemoWindowDataset(
        args.data,
        obs_horizon=getattr(config, "obs_horizon", 1),
        action_horizon=getattr(config, "chunk_size", 1),
        keys=keys,
        max_windows=args.max_windows,
    )
    if hasattr(policy, "set_normalization"):
        policy.set_normalization(dataset.stats)
    if args.init_from:
        init = Path(args.init_from)
        init_cfg = json.loads((init / "config.json").read_text())
        if init_cfg.get("lora_applied") and hasattr(policy, "set_stage"):
            policy.set_stage(3)
        load_policy_weights(init, policy)
    stages = [1, 2, 3] if args.stage == "all" else [int(args.stage)]
    if not hasattr(policy, "set_stage"):
        stages = [None]
    rank = dist_info()[0]
    final = None
    for stage in stages:
        i = (stage or 1) - 1
        lr = args.lr if args.lr is not None else getattr(config, "stage_lr", (1e-4,) * 3)[i]
        bs = args.batch_size if args.batch_size is not None else getattr(config, "stage_batch_size", (32,) * 3)[i]
        cfg = TrainConfig(
            output_dir=args.output_dir,
            steps=args.steps,
            batch_size=bs,
            lr=lr,
            weight_decay=getattr(config, "weight_decay", 0.01),
            seed=args.seed,
            num_workers=args.num_workers,
            log_every=args.log_every,
            save_every=args.save_every,
            resume=args.resume,
            stage=stage,
        )
        final = train_stage(policy, dataset, cfg)
    if rank == 0:
        logger.info("done: %s", final)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
