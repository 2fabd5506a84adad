"""OpenVLA baseline (Kim, Pertsch, Karamcheti et al., 2024, "OpenVLA: An Open-Source Vision-Language-Action
Model", arXiv:2406.09246), one of the implicit VLAs of the TriRelVLA paper's Table 1.

Kept: the Prismatic vision backbone (SigLIP and DINOv2 patch features concatenated channel-wise), an MLP
projector into the LLM's embedding space, a causal LLM over [instruction || visual tokens || action tokens], and
OpenVLA's action tokenization: each dimension of the q01/q99-normalised action is cut into 256 uniform bins in
[-1, 1], the bins overwrite the 256 last (least used) entries of the LLM vocabulary, training is next-token
cross-entropy on the action tokens only (teacher forcing), and inference decodes the 7 tokens autoregressively
(greedy) and maps them back to bin centres. One third-person image, one action per step, no proprioception.

Changed for the small scale: Llama-2-7B -> the tiny random Qwen3 of `policies.common.backbones` (a
`qwen3_path` loads a real one), SigLIP-so400m / DINOv2-L -> their tiny random configs, the LM head is tied to
the input embedding and evaluated on the 256 action rows only, decoding recomputes the prefix at each of the 7
steps (no KV cache; identical outputs), and the instruction (left padded) comes before the visual tokens so that
padding stays at the left.
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F

from trirelvla_agent.policies.common.backbones import build_qwen3
from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.encoders import PatchEncoder
from trirelvla_agent.policies.common.heads import Projector
from trirelvla_agent.policies.common.llm import causal_allowed, positions, run_llm
from trirelvla_agent.policies.openvla.configuration_openvla import OpenVLAConfig


class OpenVLAPolicy(BaselinePolicy):
    """Vision tokens + instruction -> 7 action tokens, each one of `n_bins` bins."""

    config_class = OpenVLAConfig

    def __init__(self, config: OpenVLAConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.encoder = PatchEncoder(config, use_dinov2=True)
        self.llm = build_qwen3(config.backbones["qwen3"], config.qwen3_path)
        self.projector = Projector(self.encoder.out_dim, self.llm.config.hidden_size)
        vocab = self.llm.config.vocab_size
        self.register_buffer("action_ids", torch.arange(vocab - config.n_bins, vocab), persistent=False)
        edges = torch.linspace(-1.0, 1.0, config.n_bins + 1)
        self.register_buffer("bin_centres", (edges[:-1] + edges[1:]) / 2, persistent=False)

    # ---- action tokenizer ----
    def to_bins(self, a: torch.Tensor) -> torch.Tensor:
        """Normalised actions in [-1, 1] (...,) -> bin indices (...,) in [0, n_bins)."""
        n = self.config.n_bins
        return ((a.clamp(-1.0, 1.0) + 1.0) / 2.0 * n).long().clamp(0, n - 1)

    def from_bins(self, bins: torch.Tensor) -> torch.Tensor:
        return self.bin_centres[bins]

    # ---- model ----
    def prefix(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """[instruction || visual tokens] embeddings (B, L + Nv, D) and their validity (B, L + Nv)."""
        vis = self.projector(self.encoder(b["images"][:, -1]))  # current frame: (B, Nv, D)
        text = self.llm.get_input_embeddings()(b["input_ids"])  # (B, L, D)
        valid = torch.cat([b["attention_mask"], b["attention_mask"].new_ones(vis.shape[:2])], dim=1)
        return torch.cat([text, vis], dim=1), valid

    def action_logits(self, prefix: torch.Tensor, valid: torch.Tensor, bins: torch.Tensor) -> torch.Tensor:
        """Logits (B, k + 1, n_bins) of action tokens 0..k given the first k bins (B, k) (teacher forcing)."""
        embed = self.llm.get_input_embeddings()
        k = bins.shape[1]
        h = torch.cat([prefix, embed(self.action_ids[bins])], dim=1)  # (B, S + k, D)
        valid = torch.cat([valid, valid.new_ones(valid.shape[0], k)], dim=1)
        states = run_llm(self.llm, h, causal_allowed(valid), positions(valid))  # (B, S + k, D)
        states = states[:, prefix.shape[1] - 1 :]  # the state before each action token: (B, k + 1, D)
        return states @ embed.weight[self.action_ids].T  # tied head on the action rows: (B, k + 1, n_bins)

    def compute_loss(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        target = self.to_bins(b["actions"][:, 0])  # (B, 7)
        prefix, valid = self.prefix(b)
        logits = self.action_logits(prefix, valid, target[:, :-1])  # (B, 7, n_bins)
        loss = F.cross_entropy(logits.flatten(0, 1), target.flatten())
        acc = (logits.argmax(-1) == target).float().mean()
        return loss, {"loss_ce": float(loss.detach()), "token_acc": float(acc)}

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        prefix, valid = self.prefix(b)
        bins = torch.zeros(prefix.shape[0], 0, dtype=torch.long, device=prefix.device)
        for _ in range(self.config.action_dim):  # greedy autoregressive decoding
            nxt = self.action_logits(prefix, valid, bins)[:, -1].argmax(-1, keepdim=True)  # (B, 1)
            bins = torch.cat([bins, nxt], dim=1)
        return self.from_bins(bins).unsqueeze(1)  # (B, 1, 7)
