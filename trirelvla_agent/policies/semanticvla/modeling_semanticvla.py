"""SemanticVLA baseline (Li, Zhang et al., 2025, "SemanticVLA: Semantic-Aligned Sparsification and Enhancement
for Efficient Robotic Manipulation", arXiv:2511.10518), a structured VLA of the TriRelVLA paper's Table 1.

Kept: the semantic-aligned sparsification of both vision streams before the LLM: (1) instruction-driven pruning
of the SigLIP tokens: each patch token is scored by its similarity to the instruction embedding and only the
top-k tokens of all views go on (a hard top-k; the kept tokens are gated by the sigmoid of their score so that
the scorer learns from the action loss); (2) geometry-aware aggregation of the DINOv2 tokens into a few
instruction-conditioned geometric query tokens (learnable queries plus the instruction embedding, cross-attending
the geometric features); both are projected into the LLM, which runs over
[instruction || selected tokens || geometric queries || proprio]; actions come from the action head shared with
TriRelVLA (chunk queries over the LLM states) with an L1 loss.

Changed for the small scale: OpenVLA-OFT's 7B backbone -> tiny random Qwen3 / SigLIP / DINOv2 (`*_path` loads
real ones); the semantic-hierarchical fuser and the SA-coupler are reduced to the concatenation above and the
shared chunk head.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from trirelvla_agent.policies.common.backbones import build_qwen3
from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.encoders import PatchEncoder, masked_mean, select_top_k
from trirelvla_agent.policies.common.heads import ActionChunkHead, Projector
from trirelvla_agent.policies.common.llm import causal_allowed, positions, run_llm
from trirelvla_agent.policies.common.losses import l1_action_loss
from trirelvla_agent.policies.semanticvla.configuration_semanticvla import SemanticVLAConfig


class SemanticVLAPolicy(BaselinePolicy):
    """Sparse, instruction-aligned visual tokens -> Qwen3 -> action chunk (B, T, A)."""

    config_class = SemanticVLAConfig

    def __init__(self, config: SemanticVLAConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.encoder = PatchEncoder(config, use_dinov2=True)
        self.llm = build_qwen3(config.backbones["qwen3"], config.qwen3_path)
        D = self.llm.config.hidden_size
        self.sem_proj = Projector(self.encoder.d_sem, D)
        self.score_text = nn.Linear(D, D)  # instruction -> query of the token scorer
        self.geo_in = nn.Linear(self.encoder.d_geo, D)
        self.geo_queries = nn.Parameter(torch.randn(config.n_geo_queries, D) * D**-0.5)
        self.geo_attn = nn.MultiheadAttention(D, 2 if D % 2 == 0 else 1, batch_first=True)
        self.geo_proj = Projector(D, D)
        self.proprio_proj = Projector(config.proprio_dim, D)
        self.action_head = ActionChunkHead(D, config.action_head_dim, config.chunk_size, config.action_dim)

    def tokens(self, b: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """LLM input (B, S, D), its validity (B, S), the selected indices (B, k) and all scores (B, N)."""
        f_sem, f_geo = self.encoder.encode(b["images"][:, -1])  # (B, N, Ds), (B, N, Dg)
        text = self.llm.get_input_embeddings()(b["input_ids"])  # (B, L, D)
        instr = masked_mean(text, b["attention_mask"])  # (B, D)
        sem = self.sem_proj(f_sem)  # (B, N, D)
        scores = torch.einsum("bnd,bd->bn", sem, self.score_text(instr)) / sem.shape[-1] ** 0.5  # (B, N)
        kept, idx = select_top_k(sem, scores, self.config.top_k)  # (B, k, D)
        g = self.geo_in(f_geo)  # (B, N, D)
        q = self.geo_queries.unsqueeze(0) + instr.unsqueeze(1)  # instruction-conditioned queries (B, M, D)
        geo, _ = self.geo_attn(q, g, g, need_weights=False)
        geo = self.geo_proj(geo + q)  # (B, M, D)
        prop = self.proprio_proj(b["proprio_norm"][:, -1]).unsqueeze(1)  # (B, 1, D)
        h = torch.cat([text, kept, geo, prop], dim=1)
        valid = torch.cat(
            [b["attention_mask"], b["attention_mask"].new_ones(h.shape[0], h.shape[1] - text.shape[1])], 1
        )
        return {"h": h, "valid": valid, "idx": idx, "scores": scores}

    def _predict(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        t = self.tokens(b)
        states = run_llm(self.llm, t["h"], causal_allowed(t["valid"]), positions(t["valid"]))  # (B, S, D)
        return self.action_head(states, t["valid"])  # (B, T, A)

    def compute_loss(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        loss = l1_action_loss(self._predict(b), b["actions"], b.get("action_is_pad"))
        return loss, {"loss_l1": float(loss.detach())}

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        return self._predict(b)
