"""CoA-VLA baseline (Li, Zhu, Wen et al., 2025, "Improving Vision-Language-Action Models via Chain-of-Affordance",
arXiv:2412.20451), a structured VLA whose policy reasons through affordances before acting.

Kept, from the paper's description (it has no public code): the chain of affordance: before the action, the
model produces, in order and each conditioned on the previous, the object affordance (what to act on and where
it is), the grasp affordance (where to grasp it and the gripper state), the spatial affordance (the goal region)
and the movement affordance (where to move); the affordances are fed to the action policy alongside the VLM
context (the paper's visual-textual co-injection), and they are supervised during training.

Inferred or changed: the VLM is the shared tiny one (SigLIP + DINOv2 patches of both views -> projector -> Qwen3
over [instruction || visual tokens || proprio]); the affordances are continuous quantities instead of generated
text and overlaid image points: positions in the world frame (target, grasp offset from the end effector, goal
region centre), a gripper-closed probability and a unit motion direction (`affordance.AFFORDANCES`), predicted by
a four-stage chain of learned queries over the VLM states (`chain.AffordanceChain`), each stage also fed the
previous stage's state and prediction (its own prediction, also in training: no teacher forcing); their targets
come from the demos' privileged simulator data in the training data path only (`affordance.affordance_targets`,
reached through `training_dataset`), masked where they cannot be derived; the action head is the shared
action-chunk head (L1) cross-attending the VLM states and the four affordance tokens (the paper builds on
DiffusionVLA's diffusion head); no dynamic affordance selection (every affordance is produced at every step).
At evaluation the policy reads only RGB, proprioception and the instruction (obs_mode "rgb", not privileged).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
import torch
import torch.nn.functional as F
from torch.utils.data import Dataset

from trirelvla_agent.policies.coa_vla.affordance import KEYS, VALID_KEY, AffordanceDataset
from trirelvla_agent.policies.coa_vla.chain import AffordanceChain
from trirelvla_agent.policies.coa_vla.configuration_coa_vla import CoAVLAConfig
from trirelvla_agent.policies.common.backbones import build_qwen3
from trirelvla_agent.policies.common.baseline import BaselinePolicy
from trirelvla_agent.policies.common.encoders import PatchEncoder
from trirelvla_agent.policies.common.heads import ActionChunkHead, Projector
from trirelvla_agent.policies.common.llm import causal_allowed, positions, run_llm
from trirelvla_agent.policies.common.losses import l1_action_loss
from trirelvla_agent.policies.common.processor import Normalizer, RGBProcessor

logger = logging.getLogger(__name__)


class CoAProcessor(RGBProcessor):
    """`RGBProcessor`'s batch, plus the affordance targets of a training window when it carries them (`aff_*`)."""

    def __call__(self, obs: Mapping[str, Any], normalizer: Normalizer, batched: bool = True) -> dict[str, torch.Tensor]:
        batch = super().__call__(obs, normalizer, batched)
        if all(k in obs for k in (*KEYS, VALID_KEY)):
            device = normalizer.action_q01.device
            for k in (*KEYS, VALID_KEY):
                x = torch.as_tensor(np.asarray(obs[k]) if not torch.is_tensor(obs[k]) else obs[k]).to(device)
                x = x if batched else x.unsqueeze(0)
                batch[k] = x.bool() if k == VALID_KEY else x.float()
        return batch


def _masked(err: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """Mean of err (B,) over the valid windows (B,) (0 with no grad path when none is valid)."""
    keep = valid.to(err.dtype)
    return (err * keep).sum() / keep.sum().clamp_min(1.0)


class CoAVLAPolicy(BaselinePolicy):
    """VLM states -> affordance chain (4 tokens) -> action head over [VLM states || affordance tokens]."""

    config_class = CoAVLAConfig
    processor_class: ClassVar[type[CoAProcessor]] = CoAProcessor

    def __init__(self, config: CoAVLAConfig, tokenizer: Any = None) -> None:
        super().__init__(config, tokenizer)
        self.encoder = PatchEncoder(config, use_dinov2=True)
        self.llm = build_qwen3(config.backbones["qwen3"], config.qwen3_path)
        D = self.llm.config.hidden_size
        self.projector = Projector(self.encoder.out_dim, D)
        self.proprio_proj = Projector(config.proprio_dim, D)
        self.chain = AffordanceChain(D, config.chain_dim, config.chain_heads)
        self.head = ActionChunkHead(D, config.action_head_dim, config.chunk_size, config.action_dim)
        self._warned_no_targets = False

    def training_dataset(self, dataset: Any) -> Dataset:
        """The training windows with their affordance targets (wraps a `DemoWindowDataset`)."""
        return AffordanceDataset(dataset, self.config.chunk_size)

    def _run(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        vis = self.projector(self.encoder(b["images"][:, -1]))  # (B, V*P, D)
        text = self.llm.get_input_embeddings()(b["input_ids"])  # (B, L, D)
        prop = self.proprio_proj(b["proprio_norm"][:, -1]).unsqueeze(1)  # (B, 1, D)
        B = text.shape[0]
        h = torch.cat([text, vis, prop], dim=1)
        valid = torch.cat([b["attention_mask"], b["attention_mask"].new_ones(B, vis.shape[1] + 1)], dim=1)
        states = run_llm(self.llm, h, causal_allowed(valid), positions(valid))  # (B, S, D)
        preds, aff_tokens = self.chain(states, valid)  # (B, 4, D)
        ctx = torch.cat([states, aff_tokens], dim=1)
        mask = torch.cat([valid, valid.new_ones(B, aff_tokens.shape[1])], dim=1)
        return self.head(ctx, mask), preds

    def affordance_losses(self, preds: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Per-affordance losses, each a mean over the windows whose target is valid."""
        s, valid = self.config.position_scale, b[VALID_KEY].bool()  # (B, 4)
        mse = lambda p, t: ((p - t * s) ** 2).mean(-1)  # noqa: E731  (positions predicted in scaled units)
        g = b["aff_grasp"]
        grasp = mse(preds["grasp"][:, :3], g[:, :3]) + F.binary_cross_entropy_with_logits(
            preds["grasp"][:, 3], g[:, 3], reduction="none"
        )
        movement = 1.0 - F.cosine_similarity(preds["movement"], b["aff_movement"], dim=-1, eps=1e-6)
        terms = {
            "object": mse(preds["object"], b["aff_object"]),
            "grasp": grasp,
            "spatial": mse(preds["spatial"], b["aff_spatial"]),
            "movement": movement,
        }
        return {name: _masked(err, valid[:, k]) for k, (name, err) in enumerate(terms.items())}

    def compute_loss(self, b: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        actions, preds = self._run(b)
        l1 = l1_action_loss(actions, b["actions"], b.get("action_is_pad"))
        logs = {"loss_l1": float(l1.detach())}
        if VALID_KEY not in b:
            if not self._warned_no_targets:
                logger.warning(
                    "%s: the training windows carry no affordance targets (build the dataset through "
                    "policy.training_dataset): the affordance losses are masked", self.name,
                )  # fmt: skip
                self._warned_no_targets = True
            return l1, logs
        losses = self.affordance_losses(preds, b)
        for k, (name, value) in enumerate(losses.items()):
            logs[f"loss_{name}"] = float(value.detach())
            logs[f"valid_{name}"] = float(b[VALID_KEY][:, k].float().mean())
        return l1 + self.config.affordance_weight * sum(losses.values()), logs

    def sample_actions(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        return self._run(b)[0]

    @torch.no_grad()
    def predict_affordances(self, batch: dict[str, Any], batched: bool = True) -> dict[str, torch.Tensor]:
        """The chain's affordances in metres (grasp: offset (3) and the probability that the gripper closes)."""
        preds = self._run(self.prepare(batch, batched))[1]
        s = self.config.position_scale
        grasp = torch.cat([preds["grasp"][:, :3] / s, torch.sigmoid(preds["grasp"][:, 3:])], dim=-1)
        move = F.normalize(preds["movement"], dim=-1)
        return {"object": preds["object"] / s, "grasp": grasp, "spatial": preds["spatial"] / s, "movement": move}
