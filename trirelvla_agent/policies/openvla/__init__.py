"""OpenVLA baseline (Kim et al. 2024): fused patch tokens -> projector -> LLM, 256-bin action tokens."""
