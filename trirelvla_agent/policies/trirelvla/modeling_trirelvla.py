"""TriRelVLA policy (paper §3): embedding -> triadic tokens -> relational graph -> bottleneck -> projector ->
Qwen3 over [X_l || X_r] -> action chunk; losses of §3.4; the per-stage freezing of §4.2.

The policy API is `PreTrainedPolicy`'s (through `ActionChunkPolicy`): `reset()`, `select_action(obs)` with an
action queue over the chunk, `predict_action_chunk(batch)`, `forward(batch) -> (loss, logs)`, `set_stage(1|2|3)`,
`save_pretrained(dir)`, `from_pretrained(dir)`. Observations are taken as the environment gives them, without masks.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, ClassVar

import torch
from torch import nn

from trirelvla_agent.policies.common.backbones import build_qwen3
from trirelvla_agent.policies.common.chunking import ActionChunkPolicy
from trirelvla_agent.policies.common.heads import ActionChunkHead, Projector
from trirelvla_agent.policies.common.losses import l1_action_loss
from trirelvla_agent.policies.trirelvla.bottleneck import RelationalBottleneck
from trirelvla_agent.policies.trirelvla.configuration_trirelvla import TriRelVLAConfig
from trirelvla_agent.policies.trirelvla.embedding import MultimodalEmbedding
from trirelvla_agent.policies.trirelvla.graph import RelationalGraph
from trirelvla_agent.policies.trirelvla.losses import HAND_LABELS, OBJECT_LABELS, attention_bce, masks_to_grid
from trirelvla_agent.policies.trirelvla.processor_trirelvla import TriRelVLAProcessor
from trirelvla_agent.policies.trirelvla.triadic import TriadicRepresentation

logger = logging.getLogger(__name__)

ADAPTER_DIR = "lora_adapter"

STAGE_TRAINABLE: dict[int, tuple[str, ...]] = {
    1: ("projector", "action_head"),
    2: ("triadic", "graph", "bottleneck", "projector"),
    3: ("triadic", "graph", "bottleneck", "projector", "action_head", "lora"),
}
"""Module groups updated in each training stage (paper §4.2); every other group is frozen."""


class TriRelVLAPolicy(ActionChunkPolicy):
    """The full model of paper §3, with the ablation switches of `TriRelVLAConfig`."""

    config_class: ClassVar[type[TriRelVLAConfig]] = TriRelVLAConfig
    processor_class: ClassVar[type[TriRelVLAProcessor]] = TriRelVLAProcessor
    obs_mode: ClassVar[str] = "rgbd"
    stages: ClassVar[tuple[int, ...]] = tuple(STAGE_TRAINABLE)

    def __init__(self, config: TriRelVLAConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.embedding = MultimodalEmbedding(config)
        self.llm = build_qwen3(config.backbones["qwen3"], config.qwen3_path)
        d_llm = self.llm.config.hidden_size
        self.triadic = self.graph = self.bottleneck = None
        if config.architecture == "trirelvla":
            self.triadic = TriadicRepresentation(
                config.d_model, config.n_object_queries, config.components, config.hand_proprio
            )
            if config.use_graph:
                self.graph = RelationalGraph(config)
            if config.use_bottleneck:
                self.bottleneck = RelationalBottleneck(config.d_model, config.bottleneck_tokens)
        self.projector = Projector(config.d_model, d_llm)
        self.action_head = ActionChunkHead(d_llm, config.action_head_dim, config.chunk_size, config.action_dim)
        self.stage: int | None = None
        if config.lora_applied:
            self._inject_lora()

    # ---- module groups and stages (paper §4.2) ----
    def module_groups(self) -> dict[str, list[nn.Module]]:
        e = self.embedding
        groups = {
            "encoders": [e.semantic_encoder, e.geometric_encoder],
            "triadic": [e.fusion, e.lang_proj, e.proprio_proj] + ([self.triadic] if self.triadic else []),
            "graph": [self.graph] if self.graph else [],
            "bottleneck": [self.bottleneck] if self.bottleneck else [],
            "projector": [self.projector],
            "action_head": [self.action_head],
            "llm": [self.llm],
        }
        return groups

    def lora_parameters(self) -> list[nn.Parameter]:
        return [p for n, p in self.llm.named_parameters() if "lora_" in n]

    def _inject_lora(self) -> None:
        from peft import LoraConfig, get_peft_model

        if hasattr(self.llm, "peft_config"):
            return
        cfg = LoraConfig(
            r=self.config.lora_rank,
            lora_alpha=self.config.lora_alpha,
            target_modules=list(self.config.lora_targets),
            lora_dropout=0.0,
            bias="none",
        )
        self.llm = get_peft_model(self.llm, cfg)
        self.config.lora_applied = True

    def set_stage(self, stage: int) -> list[str]:
        """Freeze everything, then unfreeze the groups of `stage` (LoRA is added to the LLM in stage 3)."""
        if stage not in STAGE_TRAINABLE:
            raise ValueError(f"stage={stage!r}: expected 1, 2 or 3")
        if stage == 3:
            self._inject_lora()
        self.requires_grad_(False)
        groups = self.module_groups()
        for g in STAGE_TRAINABLE[stage]:
            if g == "lora":
                for p in self.lora_parameters():
                    p.requires_grad_(True)
            else:
                for m in groups[g]:
                    m.requires_grad_(True)
        self.stage = stage
        return list(STAGE_TRAINABLE[stage])

    # ---- preprocessing ----
    def dataset_keys(self, available: tuple[str, ...] | list[str]) -> list[str]:
        """Observation keys to read from a dataset: the inputs, plus the masks when the data has them."""
        keys = super().dataset_keys(available)
        masks = [f"{c}_mask" for c in self.config.cameras]
        return keys + [m for m in masks if m in available]

    # ---- forward ----
    def encode(self, b: dict[str, torch.Tensor]) -> dict[str, Any]:
        """Model batch -> LLM input pieces X_l (B, L, D), X_r (B, K, D) and the attention maps."""
        emb = self.embedding(b, self.llm.get_input_embeddings())
        out: dict[str, Any] = {"X_l": emb["X_l"], "maps": {}}
        if self.triadic is None:  # basic architecture: every visual token goes to the LLM
            out["X_r"] = self.projector(emb["F_v"])
            return out
        triad = self.triadic(emb, b["attention_mask"])
        for n in ("object", "hand"):
            if n in triad:
                out["maps"][f"A_{n}"] = triad[n]["A"]
        if self.graph is not None:
            g = self.graph(triad, emb, b["proprio"])
            nodes = g["nodes"]  # (B, N, d), relation-enhanced V^
            out["maps"].update({k: v for k, v in g.items() if k.startswith("A_")})
        else:
            nodes = torch.cat([triad[n]["Z"] for n in ("object", "hand", "task") if n in triad], dim=1)
        r = self.bottleneck(nodes)[0] if self.bottleneck is not None else nodes  # (B, K, d)
        out["X_r"] = self.projector(r)
        return out

    def _actions(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, Any]]:
        enc = self.encode(b)
        x_l, x_r = enc["X_l"], enc["X_r"]
        B = x_l.shape[0]
        mask = torch.cat([b["attention_mask"], b["attention_mask"].new_ones(B, x_r.shape[1])], dim=1)  # (B, S)
        pos_ids = (mask.cumsum(-1) - 1).clamp_min(0)
        states = self.llm(
            inputs_embeds=torch.cat([x_l, x_r], dim=1), attention_mask=mask, position_ids=pos_ids
        ).last_hidden_state  # (B, S, D_llm)
        return self.action_head(states, mask), enc

    def forward(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, float]]:
        """Training loss L_total (L_act only in stage 1 or with aux_losses=False) and its parts."""
        b = self.prepare(batch)
        pred, enc = self._actions(b)
        loss_act = l1_action_loss(pred, b["actions"], b.get("action_is_pad"))
        loss, logs = loss_act, {"loss_act": float(loss_act.detach())}
        if self.config.aux_losses and self.stage != 1 and "masks" in b and enc["maps"]:
            g = self.config.grid_size
            for part, labels, lam in (
                ("object", OBJECT_LABELS, self.config.lambda_obj),
                ("hand", HAND_LABELS, self.config.lambda_hand),
            ):
                maps = [m for k, m in enc["maps"].items() if k.startswith(f"A_{part}")]
                if not maps:
                    continue
                target = masks_to_grid(b["masks"], labels, g)
                part_loss = sum(attention_bce(m, target) for m in maps) / len(maps)
                loss = loss + lam * part_loss
                logs[f"loss_{part}"] = float(part_loss.detach())
        logs["loss"] = float(loss.detach())
        return loss, logs

    @torch.no_grad()
    def attention_maps(self, batch: dict[str, Any]) -> dict[str, torch.Tensor]:
        """Object/hand attention maps on the mask grid: name -> (B, Q, V, g, g), each (b, q) summing to 1."""
        b = self.prepare(batch)
        maps = self.encode(b)["maps"]
        V, g = len(self.config.cameras), self.config.grid_size
        return {k: m.reshape(m.shape[0], m.shape[1], V, g, g) for k, m in maps.items()}

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        """Normalised actions (B, chunk_size, action_dim), one forward pass."""
        return self._actions(b)[0]

    # ---- checkpoints ----
    def save_extras(self, directory: Path) -> None:
        """normalization.json, and the LoRA adapter (safetensors) once stage 3 added it."""
        super().save_extras(directory)
        if self.config.lora_applied:
            self.llm.save_pretrained(str(directory / ADAPTER_DIR), safe_serialization=True)

    def load_weights(self, directory: str | Path) -> None:
        """Load a checkpoint's weights into this policy; one trained with LoRA (stage 3) gets the adapters first."""
        if self.read_config(directory).lora_applied:
            self._inject_lora()
        super().load_weights(directory)
