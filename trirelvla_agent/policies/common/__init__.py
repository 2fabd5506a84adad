"""What every policy folder builds on (policy folders import from here, never from each other).

- `configuration`: `PolicyConfig` (the base of every config), `BaselineConfig`, `SB3Config`, backbone sizes (no torch).
- `pretrained`: `PreTrainedPolicy`, the base of every policy (its interface and checkpoints).
- `chunking`: `ActionChunkPolicy` (processor, normaliser, action queue); `baseline`: `BaselinePolicy`;
  `sb3`: `SB3Policy`.
- `processor`: `Normalizer`, `ObservationProcessor`, `RGBProcessor`; `backbones`: SigLIP / DINOv2 / Qwen3 and the
  tokenizer.
- Building blocks: `heads` (projector, action-chunk head), `losses`, `encoders`, `llm`, `diffusion`.
"""
