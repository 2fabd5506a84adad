"""A tiny TriRelVLA memorises a few demonstration windows (stage-3 trainable set, L1 falls at least 10x)."""

import torch
from torch.utils.data import default_collate


def test_tiny_model_overfits_a_few_windows(make_policy, dataset):
    batch = default_collate([dataset[i] for i in (0, 3, 6, 9, 12, 15, 18, 21)])
    policy = make_policy(seed=0)
    policy.set_stage(3)
    b = policy.prepare(batch)  # tokenize and normalise once
    opt = torch.optim.AdamW([p for p in policy.parameters() if p.requires_grad], lr=3e-3, weight_decay=0.0)
    first = None
    for _ in range(400):
        loss, logs = policy(b)
        first = logs["loss_act"] if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        _, final = policy(b)
    print(f"L1 {first:.4f} -> {final['loss_act']:.4f}")
    assert final["loss_act"] * 10 <= first, (first, final["loss_act"])
