"""Loss of every checkpoint of a csot-train run on held-out demos: the learning curve that separates "too few
steps" (held-out loss still falling) from overfitting (held-out loss rising while the training loss falls).

    python -m trirelvla_agent.train.heldout runs/train/trirelvla-s0 --agent trirelvla --data heldout.hdf5

Each checkpoint (`<phase>/step_<n>/` and `<phase>/final/`) is loaded in eval mode and its `forward` loss (the
training loss, no augmentation) averaged over every window of `--data` (or `--max-windows` of them, spread over
the file), with a fixed torch seed so that stochastic losses (diffusion noise) draw the same noise for every
checkpoint. Prints one line per checkpoint; `--json FILE` also writes them.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, Subset

from trirelvla_agent.data import DemoWindowDataset
from trirelvla_agent.policies.factory import get_policy_class


def checkpoints(run_dir: str | Path) -> list[tuple[int, Path]]:
    """(step, folder) of every complete checkpoint of a run, in step order (final/ at its recorded step)."""
    out = []
    for cfg in Path(run_dir).glob("*/*/config.json"):
        folder = cfg.parent
        m = re.fullmatch(r"step_(\d+)", folder.name)
        if m:
            out.append((int(m.group(1)), folder))
        elif folder.name == "final" and (folder / "trainer_state.json").is_file():
            out.append((int(json.loads((folder / "trainer_state.json").read_text())["step"]), folder))
    return sorted(out)


def spread_windows(policy, files: list[str], max_windows: int) -> Subset:
    """`max_windows` windows of the demo `files` spread evenly over them (all if fewer), with the observation
    history, chunk length and keys of `policy`: the same rows for every checkpoint of one agent."""
    cfg = policy.config
    windows = DemoWindowDataset(
        files, obs_horizon=cfg.obs_horizon, action_horizon=cfg.chunk_size, keys=policy.dataset_keys
    )
    keep = np.linspace(0, len(windows) - 1, min(max_windows, len(windows))).astype(int)
    return Subset(windows, keep.tolist())


@torch.no_grad()
def heldout_loss(policy, dataset, batch_size: int = 64, seed: int = 0) -> dict[str, float]:
    """Mean of each logged loss of `policy` over `dataset` (eval mode, fixed seed)."""
    policy.eval()
    torch.manual_seed(seed)
    sums: dict[str, float] = {}
    n = 0
    for batch in DataLoader(dataset, batch_size=batch_size, shuffle=False):
        _, logs = policy(batch)
        k = len(batch["actions"])
        for name, v in logs.items():
            if name.startswith("loss"):
                sums[name] = sums.get(name, 0.0) + float(v) * k
        n += k
    return {name: v / n for name, v in sums.items()}


def main(argv: list[str] | None = None) -> int:
    """Entry point: print the held-out loss of every checkpoint of a run."""
    p = argparse.ArgumentParser(prog="python -m trirelvla_agent.train.heldout", description=__doc__)
    p.add_argument("run_dir", help="csot-train output folder")
    p.add_argument("--agent", required=True)
    p.add_argument("--data", nargs="+", required=True, help="held-out demo files (not in the training data)")
    p.add_argument("--max-windows", type=int, default=2000, help="windows used, spread over the files")
    p.add_argument("--json", default=None, help="also write the rows to this file")
    args = p.parse_args(argv)
    found = checkpoints(args.run_dir)
    if not found:
        p.error(f"no checkpoints under {args.run_dir}")
    policy_cls = get_policy_class(args.agent)
    rows = []
    base = None
    for step, folder in found:
        policy = policy_cls.from_pretrained(folder)
        if base is None:
            picked = spread_windows(policy, args.data, args.max_windows)
            base = Subset(policy.training_dataset(picked.dataset), picked.indices)
        row = {"step": step, "checkpoint": str(folder), **heldout_loss(policy, base)}
        rows.append(row)
        print(f"step {step:6d}  " + "  ".join(f"{k}={v:.4f}" for k, v in row.items() if k.startswith("loss")))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
