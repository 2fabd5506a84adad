"""Export a trained checkpoint as the weights that ship with the package (or sit beside a leaderboard row).

    python -m trirelvla_agent.train.export runs/trirelvla-s0 --agent trirelvla            # -> weights/trirelvla/
    python -m trirelvla_agent.train.export runs/x/train/final --agent openvla-oft --out DIR --n-action-steps 4

The learned parameters are stored as float16 (half the bytes); buffers (normalisation statistics, noise
schedules) stay float32. The checkpoint's config.json and extra files (normalization.json, a LoRA adapter) are
written as `save_pretrained` writes them. Evaluate the exported folder, not the float32 original: a leaderboard
row names the hash of the weights it was measured with.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from safetensors.torch import save_file

from trirelvla_agent.eval_agent import WEIGHTS_DIR, load_agent
from trirelvla_agent.policies.common.pretrained import WEIGHTS_FILE, WEIGHTS_METADATA


def export(
    checkpoint: str | Path, agent: str, out: str | Path | None = None, n_action_steps: int | None = None
) -> Path:
    """Write `checkpoint` (a checkpoint or csot-train output folder) of `agent` as fp16 weights into `out`,
    with `n_action_steps` (actions of a chunk run before re-planning, an inference setting) set if given."""
    loaded = load_agent(agent, str(checkpoint), n_action_steps=n_action_steps)  # resolves and checks both
    policy = loaded.policy
    dst = Path(out) if out is not None else WEIGHTS_DIR / agent
    policy.save_pretrained(dst)  # config.json and the extras
    params = {n for n, _ in policy.named_parameters()}
    state = {
        k: (v.detach().to(torch.float16) if k in params and v.is_floating_point() else v.detach()).contiguous().cpu()
        for k, v in policy.weights_state_dict().items()
    }
    save_file(state, str(dst / WEIGHTS_FILE), metadata=WEIGHTS_METADATA)
    return dst


def main(argv: list[str] | None = None) -> int:
    """Entry point: `python -m trirelvla_agent.train.export CHECKPOINT --agent NAME [--out DIR]`."""
    p = argparse.ArgumentParser(prog="python -m trirelvla_agent.train.export", description=__doc__)
    p.add_argument("checkpoint", help="checkpoint folder, or a csot-train output folder (its last final/)")
    p.add_argument("--agent", required=True, help="agent name the checkpoint belongs to")
    p.add_argument("--out", default=None, help="destination folder (default: the package's weights/<agent>/)")
    p.add_argument("--n-action-steps", type=int, default=None, help="actions of a chunk run before re-planning")
    args = p.parse_args(argv)
    print(export(args.checkpoint, args.agent, args.out, args.n_action_steps))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
