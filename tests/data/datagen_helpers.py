"""Helpers of the dataset tests: small generation configs over the simulator-free FakeCollector."""

from __future__ import annotations

from csot_bench.data.generate_config import GenerateConfig
from csot_bench.data.staging import episode_seed
from tests.data.fakes import FakeCollector

FAKE = "tests.data.fakes:FakeCollector"
TASKS = ("pick_cube", "push_mug", "stack_block")


def make_config(out: str, **overrides) -> GenerateConfig:
    """A small generation config over the fake collector (16 px images, 3 demos per task, in-process)."""
    kwargs = dict(
        suite="scene",
        split="train",
        episodes_per_task=3,
        out=out,
        workers=0,
        tasks=TASKS,
        image_size=16,
        collector=FAKE,
        seed=7,
    )
    kwargs.update(overrides)
    return GenerateConfig(**kwargs)


def expected_demos(cfg: GenerateConfig) -> list[tuple[str, int, object]]:
    """(task, attempt, Demo) of the first N successful attempts per task, by direct collection."""
    collector = FakeCollector(cfg.env_id, cfg.env_kwargs)
    out = []
    for task in cfg.tasks:
        kept, attempt = 0, 0
        while kept < cfg.episodes_per_task:
            demo = collector.collect(task, episode_seed(cfg.seed, task, attempt))
            if demo.success:
                out.append((task, attempt, demo))
                kept += 1
            attempt += 1
    return out
