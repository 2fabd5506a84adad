"""Training recipes: which modules train in which phase, with which optimiser settings and augmentation.

- `paper`: the paper's schedule (§4.2), meant for pretrained backbones (`--set siglip_path=... dinov2_path=...
  qwen3_path=...`): TriRelVLA trains in three stages that freeze the encoders and the LLM (stage 3 adds LoRA),
  at the stage learning rates of its config (1e-4, 2e-5, 1e-5); a single-stage baseline trains at its config's
  `lr`. Constant learning rate, no augmentation.
- `scratch`: for random backbones (the tiny and small presets). Frozen random encoders never learn anything, so
  every module trains from the first step, in one phase: AdamW at the agent's `scratch_lr` (3e-4 unless its
  config says otherwise), linear warm-up, cosine decay to a tenth, and a random shift of up to `shift_pad`
  pixels per camera (`augment.RandomShift`; depth, masks and intrinsics move consistently). The auxiliary
  losses (TriRelVLA's attention supervision) are on from the first step.
- `auto` (the default): `paper` when the config loads any pretrained backbone or one stage is asked for,
  `scratch` otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trirelvla_agent.policies.common.configuration import PolicyConfig

RECIPES = ("auto", "scratch", "paper")
PRETRAINED_FIELDS = ("siglip_path", "dinov2_path", "qwen3_path")
"""Config fields that load a pretrained backbone; any of them set makes `auto` choose `paper`."""


@dataclass(frozen=True)
class Phase:
    """One training phase: the stage handed to `policy.set_stage` and its optimiser and augmentation settings."""

    stage: int | None
    """Stage passed to `set_stage`; None: no freezing, every module trains."""
    lr: float
    """Peak AdamW learning rate."""
    batch_size: int
    """Global batch size."""
    weight_decay: float
    """AdamW weight decay."""
    warmup_steps: int = 0
    """Steps of linear warm-up from 0 to `lr`."""
    schedule: str = "constant"
    """`constant`, or `cosine`: decay from `lr` after warm-up to `lr / 10` at the last step."""
    shift_pad: int = 0
    """Random-shift augmentation in pixels (0: none)."""


def resolve(recipe: str, config: PolicyConfig) -> str:
    """`scratch` or `paper` for `recipe`, deciding `auto` by whether `config` loads a pretrained backbone."""
    if recipe not in RECIPES:
        raise ValueError(f"unknown recipe {recipe!r}; known: {list(RECIPES)}")
    if recipe != "auto":
        return recipe
    return "paper" if any(getattr(config, f, None) for f in PRETRAINED_FIELDS) else "scratch"


def phases(
    recipe: str,
    config: PolicyConfig,
    policy_stages: tuple[int | None, ...],
    steps: int,
    stage: str = "all",
    shift_pad: int = 4,
    warmup_steps: int | None = None,
) -> list[Phase]:
    """The phases of `recipe` (already resolved, or `auto`) for a policy whose `set_stage` takes `policy_stages`.

    Args:
        recipe: `auto`, `scratch` or `paper`.
        config: The agent's config (stage settings, `scratch_lr`).
        policy_stages: The policy class's `stages` ((None,) for a single-stage policy).
        steps: Optimizer steps of each phase.
        stage: `all`, or one stage of the paper recipe.
        shift_pad: Random shift of the scratch recipe in pixels.
        warmup_steps: Warm-up of the scratch recipe (default: 5% of `steps`, at most 500).
    """
    recipe = "paper" if recipe == "auto" and stage != "all" else resolve(recipe, config)
    if recipe == "scratch":
        if stage != "all":
            raise ValueError(f"--stage {stage} belongs to the paper recipe; the scratch recipe has one phase")
        warm = min(500, steps // 20) if warmup_steps is None else warmup_steps
        s = config.stage_settings(None if policy_stages == (None,) else policy_stages[-1])
        return [
            Phase(None, config.scratch_lr, s.batch_size, s.weight_decay, warm, "cosine", shift_pad)
        ]  # fmt: skip
    chosen = list(policy_stages) if stage == "all" or policy_stages == (None,) else [int(stage)]
    unknown = [c for c in chosen if c not in policy_stages]
    if unknown:
        raise ValueError(f"stage {unknown[0]} is not a training stage of this agent (stages: {list(policy_stages)})")
    out = []
    for st in chosen:
        s = config.stage_settings(st)
        out.append(Phase(st, s.lr, s.batch_size, s.weight_decay))
    return out


def learning_rate(phase: Phase, step: int, steps: int) -> float:
    """The learning rate of optimizer step `step` (0-based) of a phase of `steps` steps."""
    if step < phase.warmup_steps:
        return phase.lr * (step + 1) / phase.warmup_steps
    if phase.schedule == "constant":
        return phase.lr
    span = max(1, steps - phase.warmup_steps)
    progress = min(1.0, (step - phase.warmup_steps) / span)
    return phase.lr * (0.1 + 0.9 * 0.5 * (1.0 + math.cos(math.pi * progress)))
