"""Task-grounded relational graph (paper §3.2, eq. relational_graph).

Nodes: task-guided cross-attention injects the task tokens into the object and hand tokens,
    Z~_o = Z_o + Softmax(Z_o W_qo (Z_t W_kt)^T / sqrt(d)) Z_t W_vt,  Z~_h likewise,  V = [Z~_o || Z~_h || Z_t].
Each object/hand node re-attends the visual latent (the "attention of the object and hand nodes" that §3.4
supervises with the masks); its attention-weighted 3D position and spread give the edge geometry.
Edges (four relation-specific encoders):
    e_oh = phi_oh([Z~_h; Z~_o; dp_oh; dR_oh; d_oh; s_oh]),   e_oo = phi_oo([Z~_oi; Z~_oj; dp_ij; dR_ij; d_ij]),
    e_to = phi_to([Z_t; Z~_o]),                               e_th = phi_th([Z_t; Z~_h]).
Relation-aware graph transformer:
    alpha_ij = Softmax_j(q_i (k_j + r_ij)^T / sqrt(d)),  v^_i = v_i + sum_{j in N(i)} alpha_ij (v_j + r_ij),
    r_ij = W_r e_ij; N(i) holds the nodes that share one of the four edge types with i.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from trirelvla_agent.policies.trirelvla.configuration_trirelvla import TriRelVLAConfig
from trirelvla_agent.policies.trirelvla.triadic import attention_geometry


def quat_wxyz_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """(..., 4) unit quaternion (w, x, y, z) -> (..., 3, 3) rotation matrix."""
    q = q / q.norm(dim=-1, keepdim=True).clamp_min(1e-8)
    w, x, y, z = q.unbind(-1)
    rows = [
        1 - 2 * (y * y + z * z),
        2 * (x * y - w * z),
        2 * (x * z + w * y),
        2 * (x * y + w * z),
        1 - 2 * (x * x + z * z),
        2 * (y * z - w * x),
        2 * (x * z - w * y),
        2 * (y * z + w * x),
        1 - 2 * (x * x + y * y),
    ]
    return torch.stack(rows, dim=-1).reshape(*q.shape[:-1], 3, 3)


def _mlp(d_in: int, d: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(d_in, d), nn.GELU(), nn.Linear(d, d))


class TaskGuidedNodes(nn.Module):
    """Node construction: task-guided cross-attention, then localisation of object/hand nodes in F_v."""

    def __init__(self, d: int, ground_object: bool, ground_hand: bool) -> None:
        super().__init__()
        self.ground_object, self.ground_hand = ground_object, ground_hand
        self.w_q_o = nn.Linear(d, d) if ground_object else None  # W_{q,o}^n
        self.w_q_h = nn.Linear(d, d) if ground_hand else None  # W_{q,h}^n
        self.w_k_t = nn.Linear(d, d) if (ground_object or ground_hand) else None  # W_{k,t}^n
        self.w_v_t = nn.Linear(d, d) if (ground_object or ground_hand) else None  # W_{v,t}^n
        self.loc_q, self.loc_k = nn.Linear(d, d), nn.Linear(d, d)  # node -> visual-token attention
        self.scale = 1.0 / math.sqrt(d)

    def _inject(self, z: torch.Tensor, w_q: nn.Module, z_t: torch.Tensor) -> torch.Tensor:
        a = (w_q(z) @ self.w_k_t(z_t).transpose(1, 2) * self.scale).softmax(-1)  # (B, n, 4)
        return z + a @ self.w_v_t(z_t)

    def localise(self, z: torch.Tensor, f_v: torch.Tensor) -> torch.Tensor:
        """(B, n, d) nodes, (B, N_v, d) visual latent -> (B, n, N_v) attention distributions."""
        return (self.loc_q(z) @ self.loc_k(f_v).transpose(1, 2) * self.scale).softmax(-1)

    def forward(self, triad: dict, f_v: torch.Tensor, pos: torch.Tensor) -> dict[str, dict[str, torch.Tensor]]:
        z_t = triad["task"]["Z"] if "task" in triad else None
        out: dict[str, dict[str, torch.Tensor]] = {}
        for name, on, w_q in (("object", self.ground_object, self.w_q_o), ("hand", self.ground_hand, self.w_q_h)):
            if name not in triad:
                continue
            z = triad[name]["Z"]
            if on and z_t is not None:
                z = self._inject(z, w_q, z_t)
            a = self.localise(z, f_v)
            mean, cov = attention_geometry(a, pos)
            out[name] = {"Z": z, "A": a, "pos": mean, "cov": cov}
        if z_t is not None:
            out["task"] = {"Z": z_t}
        return out


class RelationEdges(nn.Module):
    """The four relation-specific edge encoders phi_to, phi_th, phi_oh, phi_oo on a dense (N, N) layout."""

    def __init__(self, d: int, contact_radius: float, components: tuple[str, ...], n_objects: int) -> None:
        super().__init__()
        has = set(components)
        # only the encoders of edge types whose two ends exist (paper Table 3 keeps one component)
        self.phi_oh = _mlp(2 * d + 3 + 3 + 1 + 1, d) if {"object", "hand"} <= has else None
        self.phi_oo = _mlp(2 * d + 3 + 6 + 1, d) if "object" in has and n_objects > 1 else None
        self.phi_to = _mlp(2 * d, d) if {"task", "object"} <= has else None
        self.phi_th = _mlp(2 * d, d) if {"task", "hand"} <= has else None
        self.radius = contact_radius

    def forward(self, nodes: dict, hand_pos: torch.Tensor, hand_rot: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns edges (B, N, N, d) and the neighbour mask (N, N), nodes ordered [objects | hand | tasks]."""
        names = [n for n in ("object", "hand", "task") if n in nodes]
        sizes = [nodes[n]["Z"].shape[1] for n in names]
        start = dict(zip(names, [sum(sizes[:i]) for i in range(len(sizes))]))
        sl = {n: slice(start[n], start[n] + s) for n, s in zip(names, sizes)}
        ref = nodes[names[0]]["Z"]
        B, N, d = ref.shape[0], sum(sizes), ref.shape[-1]
        E = ref.new_zeros(B, N, N, d)
        mask = torch.zeros(N, N, dtype=torch.bool, device=ref.device)

        def pair(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:  # (B, m, d), (B, n, d) -> (B, m, n, 2d)
            return torch.cat(
                [a[:, :, None].expand(-1, -1, b.shape[1], -1), b[:, None].expand(-1, a.shape[1], -1, -1)], -1
            )

        def put(si: slice, sj: slice, e: torch.Tensor) -> None:  # undirected edge: both directions
            E[:, si, sj] = e
            E[:, sj, si] = e.transpose(1, 2)
            mask[si, sj] = True
            mask[sj, si] = True

        if "object" in nodes and "hand" in nodes:
            o = nodes["object"]
            dp = o["pos"] - hand_pos[:, None]  # (B, No, 3) object relative to the hand, world frame
            dist = dp.norm(dim=-1, keepdim=True)
            dR = torch.einsum("bji,bnj->bni", hand_rot, dp) / dist.clamp_min(1e-6)  # bearing in the hand frame
            s = torch.sigmoid((self.radius - dist) / (0.2 * self.radius))  # contact / reach score
            z_h = nodes["hand"]["Z"].expand(-1, o["Z"].shape[1], -1)
            e = self.phi_oh(torch.cat([z_h, o["Z"], dp, dR, dist, s], -1))  # (B, No, d)
            put(sl["object"], sl["hand"], e[:, :, None])
        if "object" in nodes and sizes[names.index("object")] > 1:
            o = nodes["object"]
            dp = o["pos"][:, :, None] - o["pos"][:, None]  # (B, No, No, 3)
            dR = (o["cov"][:, :, None] - o["cov"][:, None]) / 0.01  # relative spread/orientation, per (10 cm)^2
            feats = torch.cat([pair(o["Z"], o["Z"]), dp, dR, dp.norm(dim=-1, keepdim=True)], -1)
            no = o["Z"].shape[1]
            off = ~torch.eye(no, dtype=torch.bool, device=ref.device)
            E[:, sl["object"], sl["object"]] = self.phi_oo(feats) * off[None, :, :, None]
            mask[sl["object"], sl["object"]] = off
        if "task" in nodes and "object" in nodes:
            put(sl["task"], sl["object"], self.phi_to(pair(nodes["task"]["Z"], nodes["object"]["Z"])))
        if "task" in nodes and "hand" in nodes:
            put(sl["task"], sl["hand"], self.phi_th(pair(nodes["task"]["Z"], nodes["hand"]["Z"])))
        return E, mask


class RelationAwareLayer(nn.Module):
    """One relation-aware graph-transformer layer (multi-head form of the equation), then a feed-forward."""

    def __init__(self, d: int, heads: int) -> None:
        super().__init__()
        self.h, self.dh = heads, d // heads
        self.norm1, self.norm2 = nn.LayerNorm(d), nn.LayerNorm(d)
        self.w_q, self.w_k, self.w_v, self.w_r = (nn.Linear(d, d) for _ in range(4))
        self.ffn = _mlp(d, 2 * d)
        self.ffn[-1] = nn.Linear(2 * d, d)

    def forward(self, v: torch.Tensor, E: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        B, N, _ = v.shape
        x = self.norm1(v)
        q = self.w_q(x).view(B, N, self.h, self.dh)
        k = self.w_k(x).view(B, 1, N, self.h, self.dh)
        val = self.w_v(x).view(B, 1, N, self.h, self.dh)
        r = self.w_r(E).view(B, N, N, self.h, self.dh)  # r_ij
        logits = torch.einsum("bihd,bijhd->bhij", q, k + r) / math.sqrt(self.dh)
        logits = logits.masked_fill(~mask, torch.finfo(logits.dtype).min)
        alpha = logits.softmax(-1) * mask  # rows without neighbours aggregate nothing
        agg = torch.einsum("bhij,bijhd->bihd", alpha, val + r).reshape(B, N, -1)
        v = v + agg
        return v + self.ffn(self.norm2(v)), alpha


class RelationalGraph(nn.Module):
    """Nodes, edges and the graph transformer: triadic tokens -> relation-enhanced nodes V^ (B, N, d)."""

    def __init__(self, config: TriRelVLAConfig) -> None:
        super().__init__()
        d = config.d_model
        self.hand_proprio = config.hand_proprio
        self.nodes = TaskGuidedNodes(d, config.task_ground_object, config.task_ground_hand)
        self.edges = RelationEdges(d, config.contact_radius, config.components, config.n_object_queries)
        self.layers = nn.ModuleList(RelationAwareLayer(d, config.graph_heads) for _ in range(config.graph_layers))

    def forward(self, triad: dict, emb: dict, proprio: torch.Tensor) -> dict[str, torch.Tensor]:
        nodes = self.nodes(triad, emb["F_v"], emb["pos"])
        B = proprio.shape[0]
        if self.hand_proprio:  # the hand's pose from proprioception (world frame)
            hand_pos, hand_rot = proprio[:, 0:3], quat_wxyz_to_matrix(proprio[:, 3:7])
        elif "hand" in nodes:  # visual-only hand: its attention-weighted position, no orientation
            hand_pos = nodes["hand"]["pos"][:, 0]
            hand_rot = torch.eye(3, device=proprio.device).expand(B, 3, 3)
        else:
            hand_pos, hand_rot = proprio.new_zeros(B, 3), torch.eye(3, device=proprio.device).expand(B, 3, 3)
        E, mask = self.edges(nodes, hand_pos, hand_rot)
        v = torch.cat([nodes[n]["Z"] for n in ("object", "hand", "task") if n in nodes], dim=1)
        for layer in self.layers:
            v, alpha = layer(v, E, mask)
        out = {"nodes": v, "edge_mask": mask}
        for n in ("object", "hand"):
            if n in nodes:
                out[f"A_{n}_node"] = nodes[n]["A"]
        return out
