"""CogACT: the cognition token conditions the DiT, classifier-free guidance, adaptive action ensembling."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.utils.data import default_collate

from tests.agent.fixtures import observation
from tests.baselines.test_overfit import overfit
from trirelvla_agent.policies.cogact.ensemble import AdaptiveEnsembler, ensemble_weights
from trirelvla_agent.policies.factory import get_policy_class


def _batch(policy, ds, idx=(0, 7)):
    return policy.prepare(default_collate([ds[i] for i in idx]))


def _randomise(module: torch.nn.Module, seed: int = 0) -> None:
    """Random weights everywhere (adaLN-Zero starts the DiT independent of its condition)."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in module.parameters():
            p.copy_(torch.randn(p.shape, generator=g) * 0.2)


def test_shapes_and_cognition_feature(make_policy):
    policy, ds = make_policy("cogact")
    b = _batch(policy.eval(), ds)
    cog = policy.cognition(b)
    assert cog.shape == (2, policy.llm.config.hidden_size)
    assert policy.sample_actions(b).shape == (2, 4, 7)
    x, t = torch.randn(2, 4, 7), torch.tensor([3, 50])
    assert policy.dit(x, t, cog).shape == (2, 4, 7)


def test_the_dit_reads_the_cognition_feature(make_policy):
    policy, ds = make_policy("cogact")
    _randomise(policy.dit)
    x, t = torch.randn(2, 4, 7), torch.tensor([10, 10])
    cog = torch.randn(2, policy.llm.config.hidden_size)
    assert not torch.allclose(policy.dit(x, t, cog), policy.dit(x, t, cog + 1.0))
    assert not torch.allclose(policy.dit(x, t, cog), policy.dit(x, t + 40, cog))  # timestep through adaLN


def test_classifier_free_guidance(make_policy):
    policy, ds = make_policy("cogact")
    _randomise(policy.dit)
    policy.eval()
    x, t = torch.randn(2, 4, 7), torch.tensor([20, 60])
    cog = torch.randn(2, policy.llm.config.hidden_size)
    e_cog = policy.dit(x, t, cog)
    e_null = policy.dit(x, t, policy.null_condition.expand_as(cog))
    torch.testing.assert_close(policy.guided_eps(x, t, cog, 1.0), e_cog)
    torch.testing.assert_close(policy.guided_eps(x, t, cog, 2.5), e_null + 2.5 * (e_cog - e_null))
    b = _batch(policy, ds)
    a1, a3 = policy.sample_actions(b, cfg_scale=1.0), policy.sample_actions(b, cfg_scale=3.0)
    assert not torch.allclose(a1, a3), "the guidance scale does not change the sampled actions"
    torch.testing.assert_close(policy.sample_actions(b), policy.sample_actions(b, cfg_scale=policy.config.cfg_scale))


def test_condition_dropout_uses_the_null_condition_in_training(make_policy):
    policy, ds = make_policy("cogact", cond_drop_prob=0.9)
    _randomise(policy.dit)
    b = _batch(policy.train(), ds)

    def loss() -> float:
        return float(policy.compute_loss(b, generator=torch.Generator().manual_seed(0))[0].detach())

    before = loss()
    with torch.no_grad():
        policy.null_condition.add_(1.0)
    assert loss() != before  # dropped conditions read the null embedding
    kept, _ = make_policy("cogact", cond_drop_prob=0.0)
    kept.load_state_dict(policy.state_dict())
    kb = _batch(kept.train(), ds)
    ref = float(kept.compute_loss(kb, generator=torch.Generator().manual_seed(0))[0].detach())
    with torch.no_grad():
        kept.null_condition.add_(1.0)
    assert float(kept.compute_loss(kb, generator=torch.Generator().manual_seed(0))[0].detach()) == ref


def test_ensemble_weights_follow_cosine_similarity():
    c = np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 0.0]])
    w = ensemble_weights(c, c[-1], alpha=0.5)
    want = np.exp(0.5 * np.array([1.0, 0.0, 1.0]))
    np.testing.assert_allclose(w, want / want.sum())
    np.testing.assert_allclose(ensemble_weights(c, c[-1], alpha=0.0), np.full(3, 1 / 3))
    with pytest.raises(ValueError, match="expected"):
        ensemble_weights(c, np.zeros(3), 0.1)


def test_ensembler_combines_the_chunks_covering_a_step():
    ens = AdaptiveEnsembler(alpha=1.0)
    chunks = [np.arange(6, dtype=np.float32).reshape(3, 2) + 10 * k for k in range(3)]  # (T=3, A=2)
    for k, c in enumerate(chunks):
        ens.add(k, c)
    cands = np.stack([chunks[0][2], chunks[1][1], chunks[2][0]])  # all predicted for step 2
    w = ensemble_weights(cands, cands[-1], 1.0)
    np.testing.assert_allclose(ens.action(2), (w[:, None] * cands).sum(0), rtol=1e-6)
    np.testing.assert_allclose(ens.action(4), chunks[2][2])  # only the newest chunk still covers step 4
    assert len(ens.chunks) == 1
    with pytest.raises(ValueError, match="step 5"):
        ens.action(5)


def test_select_action_ensembles_every_n_action_steps(make_policy, monkeypatch):
    policy, _ = make_policy("cogact", n_action_steps=2, ensemble_alpha=0.3)
    calls: list[int] = []

    def fake_chunk(obs, batched=True):
        calls.append(len(calls))
        k = len(calls)
        return torch.linspace(-0.5, 0.5, 4 * 7).view(1, 4, 7) * k  # a different chunk per prediction

    monkeypatch.setattr(policy, "predict_action_chunk", fake_chunk)
    policy.eval().reset()
    obs = observation()
    acts = [policy.select_action(obs) for _ in range(4)]
    assert len(calls) == 2  # predictions at steps 0 and 2
    first = (torch.linspace(-0.5, 0.5, 28).view(4, 7) * 1).numpy()
    second = (torch.linspace(-0.5, 0.5, 28).view(4, 7) * 2).numpy()
    np.testing.assert_allclose(acts[0], first[0], rtol=1e-6)
    np.testing.assert_allclose(acts[1], first[1], rtol=1e-6)
    cands = np.stack([first[2], second[0]])
    w = ensemble_weights(cands, cands[-1], 0.3)
    np.testing.assert_allclose(acts[2], np.clip((w[:, None] * cands).sum(0), -1, 1), rtol=1e-5)
    policy.reset()
    policy.select_action(obs)
    assert len(calls) == 3 and len(policy.ensembler.chunks) == 1  # reset forgot the old chunks


def test_without_ensembling_the_chunk_queue_is_used(make_policy):
    policy, _ = make_policy("cogact", adaptive_ensemble=False, n_action_steps=4)
    policy.eval().reset()
    obs = observation()
    acts = np.stack([policy.select_action(obs) for _ in range(4)])
    np.testing.assert_array_equal(acts, policy.predict_action_chunk(obs, batched=False)[0].numpy())


def test_save_load_round_trip_gives_identical_actions(make_policy, tmp_path, tokenizer):
    policy, _ = make_policy("cogact")
    _randomise(policy.dit)
    policy.eval().save_pretrained(tmp_path / "c")
    loaded = get_policy_class("cogact").from_pretrained(tmp_path / "c", tokenizer=tokenizer)
    obs = observation()
    policy.reset()
    loaded.reset()
    a = np.stack([policy.select_action(obs) for _ in range(3)])
    b = np.stack([loaded.select_action(obs) for _ in range(3)])
    np.testing.assert_array_equal(a, b)


def test_config_errors_name_the_field(make_policy):
    with pytest.raises(ValueError, match="cond_drop_prob"):
        make_policy("cogact", cond_drop_prob=1.0)
    with pytest.raises(ValueError, match="dit_heads"):
        make_policy("cogact", dit_dim=33)


@pytest.mark.slow
def test_cogact_overfits_a_few_windows(make_policy):
    overfit("cogact", make_policy, cond_drop_prob=0.0)
