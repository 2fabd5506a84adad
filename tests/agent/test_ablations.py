"""Every ablation switch of paper Tables 2-7 builds, has the structure it names, and trains a step."""

import pytest
import torch

from trirelvla_agent.policies.trirelvla import ABLATIONS


@pytest.mark.parametrize("name", sorted(ABLATIONS))
def test_ablation_builds_and_trains_a_step(make_policy, batch, name):
    policy = make_policy(**ABLATIONS[name])
    policy.set_stage(3)
    params = [p for p in policy.parameters() if p.requires_grad]
    before = [p.detach().clone() for p in params]
    opt = torch.optim.AdamW(params, lr=1e-3)
    loss, logs = policy(batch)
    assert torch.isfinite(loss)
    loss.backward()
    opt.step()
    assert any(not torch.equal(p, b) for p, b in zip(params, before))
    assert policy.predict_action_chunk(batch).shape == (4, policy.config.chunk_size, 7)

    cfg = policy.config
    x_r = policy.encode(policy.prepare(batch))["X_r"]
    if name == "basic":
        assert policy.triadic is None and policy.graph is None
        assert x_r.shape[1] == len(cfg.cameras) * cfg.grid_size**2  # every visual token goes to the LLM
    elif name == "no_bottleneck":
        assert policy.bottleneck is None and x_r.shape[1] == cfg.n_nodes
    else:
        assert x_r.shape[1] == cfg.bottleneck_tokens
    assert (policy.graph is None) == (name in ("basic", "no_graph"))
    assert ("loss_object" in logs) == (name not in ("basic", "no_aux_losses", "task_only", "hand_only"))
    assert ("loss_hand" in logs) == (name not in ("basic", "no_aux_losses", "task_only", "object_only"))
    if name == "no_hand_proprio":
        assert policy.triadic.anchor.query is not None
    if name.startswith("no_task_ground"):
        assert policy.graph.nodes.w_q_h is None
        assert (policy.graph.nodes.w_q_o is None) == (name == "no_task_ground")
