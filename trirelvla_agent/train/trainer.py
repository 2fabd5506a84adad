"""The generic trainer of every policy learned from demonstrations (`PreTrainedPolicy` with `learns_online` False):
it calls `set_stage(stage)`, `forward(batch) -> (loss, logs)`, `after_optimizer_step()`, `save_pretrained(dir)` and
`load_weights(dir)`.

It runs single-process, or data-parallel (DDP) when launched by `torchrun` or `accelerate launch` (both set
RANK / WORLD_SIZE / LOCAL_RANK): gloo on CPU, NCCL on GPUs, with no code change. Per stage it saves
`<output>/stage<k>/step_<n>/` checkpoints (policy files + optimizer state) and `<output>/stage<k>/final/`,
writes `metrics.jsonl`, shows a progress bar, and resumes from the latest complete checkpoint.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from torch import nn
from torch.utils.data import DataLoader, Dataset, Sampler
from tqdm.auto import tqdm

from trirelvla_agent.policies.common.pretrained import PreTrainedPolicy
from trirelvla_agent.train.augment import RandomShift
from trirelvla_agent.train.checkpoint import STATE_FILE, latest_checkpoint, load_training_state, save_training_state
from trirelvla_agent.train.recipes import Phase, learning_rate

logger = logging.getLogger(__name__)


@dataclass
class TrainConfig:
    """Settings of one training stage."""

    output_dir: str
    """Folder for checkpoints and metrics."""
    steps: int = 1000
    """Optimizer steps of this stage."""
    batch_size: int = 32
    """Global batch size (split over processes)."""
    lr: float = 1e-4
    """AdamW learning rate."""
    weight_decay: float = 0.01
    """AdamW weight decay."""
    grad_clip: float = 1.0
    """Gradient-norm clip (0: none)."""
    seed: int = 0
    """Seed of parameter-free randomness: data order and the torch RNG."""
    num_workers: int = 0
    """DataLoader worker processes."""
    log_every: int = 10
    """Steps between logged metrics."""
    save_every: int = 500
    """Steps between checkpoints (the final one is always saved)."""
    resume: bool = False
    """Continue from the stage's latest checkpoint if there is one."""
    stage: int | None = None
    """Training stage passed to `policy.set_stage` (None: no freezing, every module trains)."""
    warmup_steps: int = 0
    """Steps of linear learning-rate warm-up."""
    schedule: str = "constant"
    """Learning-rate schedule after warm-up: `constant`, or `cosine` (to lr / 10 at the last step)."""
    shift_pad: int = 0
    """Random-shift augmentation of every camera in pixels (0: none); see `augment.RandomShift`."""

    def __post_init__(self) -> None:
        if self.schedule not in ("constant", "cosine"):
            raise ValueError(f"schedule={self.schedule!r}: expected 'constant' or 'cosine'")
        if self.warmup_steps < 0 or self.shift_pad < 0:
            raise ValueError(f"warmup_steps={self.warmup_steps}, shift_pad={self.shift_pad}: must be >= 0")
        for name in ("steps", "batch_size", "log_every", "save_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}={getattr(self, name)}: must be >= 1")
        if self.lr <= 0:
            raise ValueError(f"lr={self.lr}: must be > 0")


def dist_info() -> tuple[int, int, int]:
    """(rank, world_size, local_rank), initialising the process group once under torchrun/accelerate."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        dist.init_process_group(backend="nccl" if torch.cuda.is_available() else "gloo")
    if world > 1:
        return dist.get_rank(), dist.get_world_size(), int(os.environ.get("LOCAL_RANK", "0"))
    return 0, 1, 0


class EpochSampler(Sampler[int]):
    """Seeded permutation per epoch, sharded over ranks, starting `skip` batches in (for resuming). With
    `weights` (one probability per window) an epoch is instead n seeded draws with replacement from them."""

    def __init__(
        self, n: int, seed: int, rank: int, world: int, per_rank_batch: int, weights: np.ndarray | None = None
    ) -> None:
        self.n, self.seed, self.rank, self.world, self.bs = n, seed, rank, world, per_rank_batch
        self.epoch, self.skip = 0, 0
        if weights is not None and (len(weights) != n or not np.all(np.isfinite(weights)) or np.any(weights < 0)):
            raise ValueError(f"sampling weights: expected {n} finite non-negative values, got {len(weights)}")
        self.weights = None if weights is None else torch.as_tensor(weights, dtype=torch.float64)

    def __iter__(self) -> Iterator[int]:
        g = torch.Generator().manual_seed(self.seed + self.epoch)
        if self.weights is None:
            perm = torch.randperm(self.n, generator=g)
        else:
            perm = torch.multinomial(self.weights, self.n, replacement=True, generator=g)
        per_rank = self.n // self.world
        mine = perm[self.rank * per_rank : (self.rank + 1) * per_rank][self.skip * self.bs :]
        return iter(mine.tolist())

    def __len__(self) -> int:
        return self.n // self.world - self.skip * self.bs


def _unwrap(model: nn.Module) -> PreTrainedPolicy:
    return model.module if isinstance(model, nn.parallel.DistributedDataParallel) else model


def train_stage(
    policy: PreTrainedPolicy, dataset: Dataset, cfg: TrainConfig, weights: np.ndarray | None = None
) -> Path:
    """Train `policy` for `cfg.steps` steps, drawing windows by `weights` if given (see `EpochSampler`);
    returns the stage's final checkpoint folder."""
    rank, world, local_rank = dist_info()
    device = torch.device(f"cuda:{local_rank}") if torch.cuda.is_available() else torch.device("cpu")
    torch.manual_seed(cfg.seed + rank)
    stage_dir = Path(cfg.output_dir) / (f"stage{cfg.stage}" if cfg.stage is not None else "train")
    final = stage_dir / "final"
    if cfg.resume and (final / STATE_FILE).is_file():
        logger.info("stage %s already finished in %s", cfg.stage, final)
        if cfg.stage is not None:
            policy.set_stage(cfg.stage)
        policy.load_weights(final)
        return final
    if cfg.stage is not None:
        groups = policy.set_stage(cfg.stage)
        logger.info("stage %d: training %s", cfg.stage, ", ".join(groups))
    policy.to(device).train()
    params = [p for p in policy.parameters() if p.requires_grad]
    if not params:
        raise ValueError(f"stage {cfg.stage}: the policy has no trainable parameters")
    opt = torch.optim.AdamW(params, lr=cfg.lr, weight_decay=cfg.weight_decay)
    step = 0
    ckpt = latest_checkpoint(stage_dir) if cfg.resume else None
    if ckpt is not None:
        policy.load_weights(ckpt)
        step = int(load_training_state(ckpt, policy, opt)["step"])
        logger.info("resumed stage %s from %s at step %d", cfg.stage, ckpt, step)
    model: nn.Module = policy
    if world > 1:
        model = nn.parallel.DistributedDataParallel(
            policy, device_ids=[local_rank] if device.type == "cuda" else None, find_unused_parameters=True
        )
    per_rank = max(1, cfg.batch_size // world)
    if len(dataset) < per_rank * world:
        raise ValueError(f"dataset has {len(dataset)} windows, fewer than one batch of {per_rank * world}")
    sampler = EpochSampler(len(dataset), cfg.seed, rank, world, per_rank, weights)
    batches_per_epoch = len(dataset) // world // per_rank
    sampler.epoch, sampler.skip = divmod(step, batches_per_epoch)
    bar = tqdm(total=cfg.steps, initial=step, disable=rank != 0, desc=f"stage {cfg.stage}", dynamic_ncols=True)
    metrics_path = stage_dir / "metrics.jsonl"
    if rank == 0:
        stage_dir.mkdir(parents=True, exist_ok=True)
    phase = Phase(cfg.stage, cfg.lr, cfg.batch_size, cfg.weight_decay, cfg.warmup_steps, cfg.schedule, cfg.shift_pad)
    shift = RandomShift(cfg.shift_pad)
    while step < cfg.steps:
        loader = DataLoader(dataset, batch_size=per_rank, sampler=sampler, num_workers=cfg.num_workers, drop_last=True)
        for batch in loader:
            for group in opt.param_groups:
                group["lr"] = learning_rate(phase, step, cfg.steps)
            if cfg.shift_pad:  # seeded by (seed, rank, step): a resumed run draws the same shifts
                gen = torch.Generator().manual_seed((cfg.seed * 1_000_003 + rank) * 10_000_019 + step)
                batch = shift(batch, gen)
            loss, logs = model(batch)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            if cfg.grad_clip > 0:
                logs["grad_norm"] = float(torch.nn.utils.clip_grad_norm_(params, cfg.grad_clip))
            opt.step()
            _unwrap(model).after_optimizer_step()
            logs["lr"] = opt.param_groups[0]["lr"]
            step += 1
            bar.update(1)
            if rank == 0 and (step % cfg.log_every == 0 or step == cfg.steps):
                bar.set_postfix(loss=f"{logs['loss']:.4f}")
                logger.info("stage %s step %d %s", cfg.stage, step, " ".join(f"{k}={v:.4g}" for k, v in logs.items()))
                with metrics_path.open("a") as f:
                    f.write(json.dumps({"step": step, "stage": cfg.stage, **logs}) + "\n")
            if step % cfg.save_every == 0 and step < cfg.steps:  # the last step is saved as final/
                _save(stage_dir / f"step_{step}", policy, opt, step, cfg, rank, world)
            if step >= cfg.steps:
                break
        sampler.epoch, sampler.skip = sampler.epoch + 1, 0
    bar.close()
    _save(final, policy, opt, step, cfg, rank, world)
    return final


def _save(
    directory: Path, policy: nn.Module, opt: torch.optim.Optimizer, step: int, cfg: TrainConfig, rank: int, world: int
) -> None:
    if rank == 0:
        policy = _unwrap(policy)
        policy.save_pretrained(directory)
        save_training_state(directory, policy, opt, {"step": step, "stage": cfg.stage, "world_size": world})
        logger.info("saved %s", directory)
    if world > 1:
        dist.barrier()
