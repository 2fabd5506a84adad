"""The equations of paper §3, checked against direct computations on small random inputs."""

import math

import torch

from trirelvla_agent.policies.trirelvla.bottleneck import RelationalBottleneck
from trirelvla_agent.policies.trirelvla.graph import RelationAwareLayer, RelationEdges, quat_wxyz_to_matrix
from trirelvla_agent.policies.trirelvla.triadic import TaskDecomposition, attention_geometry


def test_relation_aware_attention_matches_the_equation():
    torch.manual_seed(0)
    d, N = 8, 5
    layer = RelationAwareLayer(d, heads=1).eval()
    v, E = torch.randn(1, N, d), torch.randn(1, N, N, d)
    mask = torch.ones(N, N, dtype=torch.bool)
    mask[0, 1] = mask[1, 0] = False  # no edge between nodes 0 and 1
    out, alpha = layer(v, E, mask)
    x = layer.norm1(v)[0]
    q, k, val, r = layer.w_q(x), layer.w_k(x), layer.w_v(x), layer.w_r(E[0])
    logits = torch.einsum("id,ijd->ij", q, k[None] + r) / math.sqrt(d)  # q_i (k_j + r_ij)
    logits[~mask] = -torch.inf
    a = logits.softmax(-1)
    v_hat = v[0] + torch.einsum("ij,ijd->id", a, val[None] + r)  # v_i + sum_j alpha_ij (v_j + r_ij)
    torch.testing.assert_close(alpha[0, 0], a)
    torch.testing.assert_close(out[0], v_hat + layer.ffn(layer.norm2(v_hat)))
    assert alpha[0, 0, 0, 1] == 0


def test_bottleneck_pools_nodes_into_k_tokens():
    torch.manual_seed(0)
    b = RelationalBottleneck(6, 3)
    nodes = torch.randn(2, 7, 6)
    r, alpha = b(nodes)
    assert r.shape == (2, 3, 6)
    torch.testing.assert_close(alpha.sum(-1), torch.ones(2, 3))
    w = b.w.weight  # rows w_k
    expected = torch.einsum("bki,bid->bkd", (nodes @ w.T).transpose(1, 2).softmax(-1), nodes)
    torch.testing.assert_close(r, expected)


def test_task_decomposition_ignores_padding():
    torch.manual_seed(0)
    dec = TaskDecomposition(8)
    f = torch.randn(1, 6, 8)
    mask = torch.tensor([[0, 0, 1, 1, 1, 1]])
    out = dec(f, mask)
    assert out["Z"].shape == (1, 4, 8)
    assert torch.all(out["A"][..., :2] == 0)
    f2 = f.clone()
    f2[:, :2] = 100.0  # padded positions do not matter
    torch.testing.assert_close(dec(f2, mask)["Z"], out["Z"])


def test_edge_geometry_uses_attention_positions_and_hand_pose():
    torch.manual_seed(0)
    d = 8
    edges = RelationEdges(d, contact_radius=0.05, components=("object", "hand", "task"), n_objects=2)
    attn = torch.tensor([[[1.0, 0.0], [0.0, 1.0]]])  # object 0 on token 0, object 1 on token 1
    pos = torch.tensor([[[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]]])
    mean, cov = attention_geometry(attn, pos)
    nodes = {
        "object": {"Z": torch.randn(1, 2, d), "pos": mean, "cov": cov},
        "hand": {"Z": torch.randn(1, 1, d)},
        "task": {"Z": torch.randn(1, 4, d)},
    }
    R = quat_wxyz_to_matrix(torch.tensor([[1.0, 0.0, 0.0, 0.0]]))
    E_near, mask = edges(nodes, torch.tensor([[0.0, 0.0, 0.0]]), R)
    E_far, _ = edges(nodes, torch.tensor([[0.0, 0.0, 1.0]]), R)
    assert mask.shape == (7, 7) and not mask.diagonal().any()
    assert not mask[3:, 3:].any()  # no task-task edges
    assert not torch.allclose(E_near[:, :2, 2], E_far[:, :2, 2])  # object-hand edges follow the hand
    torch.testing.assert_close(E_near[:, 0, 1], E_far[:, 0, 1])  # object-object edges do not
    torch.testing.assert_close(E_near[:, 2, 0], E_near[:, 0, 2])  # undirected


def test_quaternion_to_matrix():
    q = torch.tensor([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])  # 90 deg about z
    R = quat_wxyz_to_matrix(q)
    torch.testing.assert_close(R @ torch.tensor([1.0, 0.0, 0.0]), torch.tensor([0.0, 1.0, 0.0]), atol=1e-6, rtol=0)
