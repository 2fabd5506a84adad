"""Open-loop action error of trained checkpoints on demo windows, beside the mean action: whether a policy's
sampled actions (its inference path, not its training loss) follow the expert at all.

    python -m trirelvla_agent.train.openloop trirelvla_agent/weights/octo --agent octo --data heldout.hdf5

For every window (or `--max-windows`, spread over the files) the policy predicts a chunk from the window's
observation (`predict_action_chunk`, eval mode, fixed seed) and the first `n_action_steps` actions, the ones
`select_action` executes before re-planning, are compared with the demo's actions in env units (the same rows
for every checkpoint). The reference is the mean action of those windows: a policy whose error is not clearly
below it has learned nothing usable, whatever its training loss says. Prints one line per checkpoint (position
L1, rotation L1, gripper sign agreement, and the position error as a fraction of the mean action's);
`--json FILE` also writes them.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader

from trirelvla_agent.policies.factory import get_policy_class
from trirelvla_agent.train.heldout import spread_windows


def action_errors(pred: np.ndarray, target: np.ndarray) -> dict[str, float]:
    """Errors of actions (N, 7) against targets (N, 7): position and rotation mean L1, gripper sign agreement."""
    return {
        "pos_l1": float(np.abs(pred[:, :3] - target[:, :3]).mean()),
        "rot_l1": float(np.abs(pred[:, 3:6] - target[:, 3:6]).mean()),
        "gripper_agree": float((np.sign(pred[:, 6]) == np.sign(target[:, 6])).mean()),
    }


@torch.no_grad()
def predicted_and_target(policy, dataset, batch_size: int = 32, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The executed actions of each window's predicted chunk and the demo's, both (N * n_action_steps, 7)."""
    policy.eval()
    torch.manual_seed(seed)
    steps = int(getattr(policy.config, "n_action_steps", 1))
    preds, targets = [], []
    for batch in DataLoader(dataset, batch_size=batch_size, shuffle=False):
        target = np.asarray(batch["actions"], dtype=np.float64)[:, :steps]
        pred = policy.predict_action_chunk(batch).float().cpu().numpy()[:, :steps]
        preds.append(pred.reshape(-1, pred.shape[-1]))
        targets.append(target.reshape(-1, target.shape[-1]))
    return np.concatenate(preds), np.concatenate(targets)


def openloop_row(policy, dataset) -> dict[str, float]:
    """The policy's errors and the mean action's on the same windows."""
    pred, target = predicted_and_target(policy, dataset)
    mine = action_errors(pred, target)
    mean = action_errors(np.broadcast_to(target.mean(axis=0), target.shape), target)
    return {
        **mine,
        **{f"mean_action_{k}": v for k, v in mean.items()},
        "pos_l1_vs_mean_action": mine["pos_l1"] / max(mean["pos_l1"], 1e-12),
    }


def main(argv: list[str] | None = None) -> int:
    """Entry point: one line of open-loop errors per checkpoint."""
    p = argparse.ArgumentParser(prog="python -m trirelvla_agent.train.openloop", description=__doc__)
    p.add_argument("checkpoints", nargs="+", help="checkpoint folders (config.json + model.safetensors)")
    p.add_argument("--agent", required=True)
    p.add_argument("--data", nargs="+", required=True, help="demo files whose windows are predicted")
    p.add_argument("--max-windows", type=int, default=500, help="windows used, spread over the files")
    p.add_argument("--json", default=None, help="also write the rows to this file")
    args = p.parse_args(argv)
    for folder in args.checkpoints:
        if not (Path(folder) / "config.json").is_file():
            p.error(f"{folder}: not a checkpoint folder (no config.json)")
    if args.max_windows < 1:
        p.error(f"--max-windows {args.max_windows}: need >= 1")
    policy_cls = get_policy_class(args.agent)
    rows, subset, horizons = [], None, None
    for folder in args.checkpoints:
        policy = policy_cls.from_pretrained(folder)
        if subset is None or horizons != (policy.config.obs_horizon, policy.config.chunk_size):
            horizons = (policy.config.obs_horizon, policy.config.chunk_size)
            subset = spread_windows(policy, args.data, args.max_windows)
        row = {"checkpoint": str(folder), "windows": len(subset), **openloop_row(policy, subset)}
        rows.append(row)
        print(
            f"{folder}  pos L1 {row['pos_l1']:.4f} (mean action {row['mean_action_pos_l1']:.4f}, ratio "
            f"{row['pos_l1_vs_mean_action']:.2f})  rot L1 {row['rot_l1']:.4f} (mean action "
            f"{row['mean_action_rot_l1']:.4f})  gripper agree {row['gripper_agree']:.3f} (mean action "
            f"{row['mean_action_gripper_agree']:.3f})  [{row['windows']} windows]"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
