"""Training-state checkpoints in safetensors + JSON (never pickle): AdamW moments, step, RNG.

Layout of one checkpoint folder: the policy's own `save_pretrained` files (loaded back with its `load_weights`)
plus `optimizer.safetensors` (per-parameter moments keyed `<param name>::<state key>`, and the torch RNG state)
and `trainer_state.json` (step, stage, parameter names in optimizer order, the param-group hyper-parameters).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import load_file, save_file
from torch import nn

OPTIM_FILE, STATE_FILE = "optimizer.safetensors", "trainer_state.json"


def save_training_state(
    directory: Path, model: nn.Module, optimizer: torch.optim.Optimizer, info: dict[str, Any]
) -> None:
    names = {id(p): n for n, p in model.named_parameters()}
    params = [p for g in optimizer.param_groups for p in g["params"]]
    order = [names[id(p)] for p in params]
    tensors: dict[str, torch.Tensor] = {"__rng_state__": torch.get_rng_state()}
    for p, name in zip(params, order):
        for key, value in optimizer.state.get(p, {}).items():
            if torch.is_tensor(value):
                tensors[f"{name}::{key}"] = value.detach().contiguous().cpu()
    save_file(tensors, str(directory / OPTIM_FILE))
    groups = [
        {k: v for k, v in g.items() if k != "params"} | {"n_params": len(g["params"])} for g in optimizer.param_groups
    ]
    (directory / STATE_FILE).write_text(json.dumps({**info, "param_names": order, "param_groups": groups}, indent=2))


def load_training_state(directory: Path, model: nn.Module, optimizer: torch.optim.Optimizer) -> dict[str, Any]:
    """Restore optimizer moments and RNG; returns the saved info (step, stage, ...)."""
    info = json.loads((directory / STATE_FILE).read_text())
    tensors = load_file(str(directory / OPTIM_FILE))
    params = dict(model.named_parameters())
    current = [
        n for n, p in model.named_parameters() if any(p is q for g in optimizer.param_groups for q in g["params"])
    ]
    if sorted(current) != sorted(info["param_names"]):
        raise ValueError(
            f"checkpoint {directory} was saved with other trainable parameters "
            f"({len(info['param_names'])} vs {len(current)} now): resume the same stage and config"
        )
    for name in info["param_names"]:
        p = params[name]
        state = {}
        for key in ("step", "exp_avg", "exp_avg_sq", "max_exp_avg_sq"):
            t = tensors.get(f"{name}::{key}")
            if t is not None:
                state[key] = t.to(p.device) if key != "step" else t
        if state:
            optimizer.state[p] = state
    for g, saved in zip(optimizer.param_groups, info["param_groups"]):
        for k, v in saved.items():
            if k != "n_params":
                g[k] = tuple(v) if isinstance(v, list) else v
    torch.set_rng_state(tensors["__rng_state__"])
    return info


def latest_checkpoint(stage_dir: Path) -> Path | None:
    """The highest `step_N` folder with a complete training state, or None."""
    if not stage_dir.is_dir():
        return None
    steps = [p for p in stage_dir.glob("step_*") if (p / STATE_FILE).is_file()]
    return max(steps, key=lambda p: int(p.name.split("_")[1]), default=None)
