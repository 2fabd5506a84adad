"""Training recipes: scratch (everything trains, warm-up + cosine, random shifts) and the paper's stages."""

import json

import pytest
import torch

from trirelvla_agent.policies.diffusion_policy.configuration_diffusion_policy import DiffusionConfig
from trirelvla_agent.policies.trirelvla import TriRelVLAConfig
from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy
from trirelvla_agent.train.cli import main
from trirelvla_agent.train.recipes import Phase, learning_rate, phases, resolve

COMMON = ["--batch-size", "4", "--log-every", "1", "--save-every", "1"]


def test_auto_picks_paper_only_for_pretrained_backbones_or_one_stage():
    tiny = TriRelVLAConfig.from_preset("tiny")
    assert resolve("auto", tiny) == "scratch"
    assert resolve("auto", TriRelVLAConfig.from_preset("tiny", siglip_path="/some/siglip")) == "paper"
    assert [p.stage for p in phases("auto", tiny, (1, 2, 3), 100, stage="2")] == [2]
    with pytest.raises(ValueError, match="unknown recipe 'fast'"):
        resolve("fast", tiny)


def test_scratch_is_one_phase_with_everything_trained_and_paper_keeps_the_stage_settings():
    tiny = TriRelVLAConfig.from_preset("tiny")
    (scratch,) = phases("scratch", tiny, (1, 2, 3), 1000, shift_pad=4)
    assert scratch == Phase(None, tiny.scratch_lr, 32, tiny.weight_decay, 50, "cosine", 4)
    paper = phases("paper", tiny, (1, 2, 3), 1000)
    assert [(p.stage, p.lr, p.batch_size, p.shift_pad, p.schedule) for p in paper] == [
        (1, 1e-4, 64, 0, "constant"), (2, 2e-5, 32, 0, "constant"), (3, 1e-5, 32, 0, "constant")
    ]  # fmt: skip
    dp = DiffusionConfig.from_preset("tiny")
    assert [(p.stage, p.lr) for p in phases("paper", dp, (None,), 10)] == [(None, dp.lr)]
    assert [(p.stage, p.lr) for p in phases("scratch", dp, (None,), 10)] == [(None, dp.scratch_lr)]
    with pytest.raises(ValueError, match="--stage 2 belongs to the paper recipe"):
        phases("scratch", tiny, (1, 2, 3), 10, stage="2")


def test_learning_rate_warms_up_then_decays_to_a_tenth():
    p = Phase(None, 1e-3, 32, 0.0, warmup_steps=10, schedule="cosine")
    lrs = [learning_rate(p, s, 110) for s in range(110)]
    assert lrs[0] == pytest.approx(1e-4) and lrs[9] == pytest.approx(1e-3)
    assert all(a >= b for a, b in zip(lrs[9:], lrs[10:], strict=False))
    assert learning_rate(p, 110, 110) == pytest.approx(1e-4)
    assert learning_rate(Phase(1, 2e-5, 32, 0.0), 57, 100) == 2e-5


def test_scratch_run_trains_every_module_and_resumes_identically(demo_file, tmp_path):
    out = tmp_path / "scratch"
    args = ["--data", demo_file, "--recipe", "scratch", "--steps", "4", "--warmup-steps", "2", *COMMON]
    assert main([*args, "--output-dir", str(out)]) == 0
    rows = [json.loads(x) for x in (out / "train" / "metrics.jsonl").read_text().splitlines()]
    assert [r["lr"] for r in rows[:2]] == pytest.approx([1.5e-4, 3e-4])
    assert "loss_object" in rows[0]  # the attention supervision is on from the first step
    torch.manual_seed(0)
    init = TriRelVLAPolicy(TriRelVLAConfig.from_preset("tiny"))
    trained = TriRelVLAPolicy.from_pretrained(out / "train" / "final")
    before = dict(init.named_parameters())
    unused = ("embedding.geometric_encoder.embeddings.mask_token",)  # DINOv2's token for masked patches: none are
    frozen = [n for n, p in trained.named_parameters() if n not in unused and torch.equal(p, before[n])]
    groups = {n.split(".")[0] for n, _ in trained.named_parameters()}
    assert {"embedding", "llm", "triadic", "graph", "bottleneck", "action_head"} <= groups
    assert not frozen, f"parameters the scratch recipe left untrained: {frozen[:5]}"
    # interrupted after step 2 (shifts seeded by step), then resumed: the same losses as the straight run
    cut = tmp_path / "cut"
    assert main([*args, "--output-dir", str(cut), "--steps", "2", "--warmup-steps", "2"]) == 0
    (cut / "train" / "final").rename(cut / "train" / "step_2")
    assert main([*args, "--output-dir", str(cut), "--resume"]) == 0
    resumed = [json.loads(x)["loss"] for x in (cut / "train" / "metrics.jsonl").read_text().splitlines()]
    assert resumed[2:] == pytest.approx([r["loss"] for r in rows[2:]], rel=1e-5)


def test_stage_with_scratch_is_a_one_line_error(demo_file, tmp_path, capsys):
    args = ["--data", demo_file, "--recipe", "scratch", "--stage", "2", "--output-dir", str(tmp_path / "x")]
    assert main(args) == 2
    assert "belongs to the paper recipe" in capsys.readouterr().err
