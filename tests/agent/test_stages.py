"""Paper §4.2 freezing: what each stage trains, that gradients reach it, and that frozen weights stay put."""

import pytest
import torch

from trirelvla_agent.policies.trirelvla.modeling_trirelvla import STAGE_TRAINABLE

EXPECTED = {
    1: {"projector", "action_head"},
    2: {"triadic", "graph", "bottleneck", "projector"},
    3: {"triadic", "graph", "bottleneck", "projector", "action_head", "lora"},
}


def _groups(policy) -> dict[str, str]:
    """Parameter name -> the module group of paper §4.2 it belongs to."""
    by_id = {id(p): g for g, mods in policy.module_groups().items() for m in mods for p in m.parameters()}
    return {n: "lora" if "lora_" in n else by_id[id(p)] for n, p in policy.named_parameters()}


@pytest.mark.parametrize("stage", [1, 2, 3])
def test_stage_trains_its_modules_only(make_policy, batch, stage):
    assert set(STAGE_TRAINABLE[stage]) == EXPECTED[stage]
    policy = make_policy()
    policy.set_stage(stage)
    named = dict(policy.named_parameters())
    groups = _groups(policy)
    trainable = {n for n, p in named.items() if p.requires_grad}
    assert {groups[n] for n in trainable} == EXPECTED[stage]
    assert all(groups[n] not in EXPECTED[stage] for n in set(named) - trainable)
    assert not any(groups[n] in ("encoders", "llm") for n in trainable)

    before = {n: p.detach().clone() for n, p in named.items()}
    opt = torch.optim.AdamW([named[n] for n in trainable], lr=1e-3)
    for _ in range(2):  # two steps: LoRA's A matrices get gradients once B is non-zero
        opt.zero_grad()
        loss, logs = policy(batch)
        loss.backward()
        opt.step()
    assert ("loss_object" in logs) == (stage != 1)  # stage 1 uses L_act only

    # every leaf module with trainable parameters received a gradient
    for mod_name, module in policy.named_modules():
        params = [p for p in module.parameters(recurse=False) if p.requires_grad]
        if params:
            assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in params), f"no gradient in {mod_name}"
    for n, p in named.items():
        changed = not torch.equal(p.detach(), before[n])
        assert changed == (n in trainable) or (n in trainable and p.grad is None), n
        if n not in trainable:
            assert not changed, f"frozen {n} changed"
