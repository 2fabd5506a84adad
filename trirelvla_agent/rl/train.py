"""Train an RL agent of the registry (the SB3 agents) on one task:

    python -m trirelvla_agent.rl.train --agent sb3-sac --task lift --steps 20000 --output-dir runs/sac-lift
    python -m trirelvla_agent.rl.train --agent sb3-ppo --task reach --set net_arch=[128,128] n_steps=512

The checkpoint goes to `<output-dir>/train/final/` (the folder layout of `csot-train`), ready for
`csot-eval --agent sb3-sac --checkpoint <output-dir>/train/final`. Any registered config class with a `train`
classmethod can be run this way; imitation agents go through `csot-train`.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from typing import Any

from trirelvla_agent.registry import get_agent, make_config

logger = logging.getLogger("csot-train-rl")


def _value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m trirelvla_agent.rl.train", description=__doc__.split("\n")[0])
    p.add_argument("--agent", required=True, help="registered RL agent (sb3-sac, sb3-ppo)")
    p.add_argument("--task", default=None, help="task to train on (default: the config's)")
    p.add_argument("--suite", default=None, help="suite whose train split gives the episodes")
    p.add_argument("--steps", type=int, default=None, help="environment steps (total_timesteps)")
    p.add_argument("--seed", type=int, default=None, help="seed of SB3 and the env")
    p.add_argument("--output-dir", default="runs/csot-train-rl", help="checkpoint folder")
    p.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE", help="config overrides, values as JSON")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    spec = get_agent(args.agent)
    if not hasattr(spec.config_cls, "train"):
        raise SystemExit(f"{args.agent} trains on demonstrations: use csot-train --agent {args.agent} --data ...")
    overrides: dict[str, Any] = {}
    for key, value in (
        ("task", args.task),
        ("suite", args.suite),
        ("total_timesteps", args.steps),
        ("seed", args.seed),
    ):
        if value is not None:
            overrides[key] = value
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--set expects FIELD=VALUE, got {item!r}")
        overrides[key] = _value(value)
    config = make_config(args.agent, "tiny", **overrides)
    final = spec.config_cls.train(config, args.output_dir)
    logger.info("done: %s", final)
    sys.stdout.write(f"{final}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
