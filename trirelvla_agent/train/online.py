"""Train an agent that learns online from reward (the SB3 agents) on one task:

    python -m trirelvla_agent.train.online --agent sb3-sac --task lift --steps 20000 --output-dir runs/sac-lift
    python -m trirelvla_agent.train.online --agent sb3-ppo --task reach --set net_arch=[128,128] n_steps=512

`csot-train --agent sb3-ppo --task reach ...` runs the same. The checkpoint goes to `<output-dir>/train/final/`
(the folder layout of `csot-train`), ready for `csot-eval --agent sb3-sac --checkpoint <output-dir>/train/final`.
Any policy with `learns_online` can be trained this way; agents trained on demonstrations go through `csot-train`.
"""

from __future__ import annotations

import argparse
import logging
import sys
from dataclasses import dataclass, field
from pathlib import Path

from csot_bench.cliargs import (
    ArgumentParser,
    UsageError,
    add_dataclass_arguments,
    check_fields,
    dataclass_from_args,
    parse_assignments,
    run_command,
)
from trirelvla_agent.policies.factory import get_config_class, get_policy_class

PROG = "python -m trirelvla_agent.train.online"
logger = logging.getLogger("csot-train-rl")


@dataclass
class OnlineTrainConfig:
    """One online training run: an agent, its config overrides and where its checkpoint goes."""

    agent: str
    """Agent that learns online from reward (sb3-sac, sb3-ppo)."""
    task: str | None = None
    """Task to train on (default: the config's)."""
    suite: str | None = None
    """Suite whose train split gives the episodes (default: the config's)."""
    steps: int | None = None
    """Environment steps (the config's total_timesteps; default: the config's)."""
    seed: int | None = None
    """Seed of SB3 and the env (default: the config's)."""
    output_dir: str = "runs/csot-train-rl"
    """Run folder; the checkpoint is written to OUTPUT_DIR/train/final."""
    set: tuple[str, ...] = field(default=(), metadata={"metavar": "FIELD=VALUE"})
    """Config overrides, values as JSON (e.g. net_arch=[128,128] n_steps=512); applied after the options above."""


def train_online(cfg: OnlineTrainConfig) -> Path:
    """Build the agent's config (UsageError for an agent that is not online or an unknown `--set` field), learn,
    and save the checkpoint; returns its folder."""
    config_cls = get_config_class(cfg.agent)
    policy_cls = get_policy_class(cfg.agent)
    if not policy_cls.learns_online:
        raise UsageError(f"{cfg.agent} trains on demonstrations: use csot-train --agent {cfg.agent} --data ...")
    flags = {"task": cfg.task, "suite": cfg.suite, "total_timesteps": cfg.steps, "seed": cfg.seed}
    sets = parse_assignments(cfg.set, "--set")
    check_fields(config_cls, sets, "--set")
    overrides = {k: v for k, v in flags.items() if v is not None} | sets
    config = config_cls.from_preset("tiny", **overrides)
    policy = policy_cls(config)
    policy.learn()
    return policy.save_pretrained(Path(cfg.output_dir) / "train" / "final")


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog=PROG, description=__doc__)
    add_dataclass_arguments(p, OnlineTrainConfig, required=("agent",))
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2: a user error, printed as one line)."""
    parser = build_parser()

    def run() -> int:
        cfg = dataclass_from_args(OnlineTrainConfig, parser.parse_args(argv))
        logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
        final = train_online(cfg)
        logger.info("done: %s", final)
        sys.stdout.write(f"{final}\n")
        return 0

    return run_command(PROG, run)


if __name__ == "__main__":
    raise SystemExit(main())
