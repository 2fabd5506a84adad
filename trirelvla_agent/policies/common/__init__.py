"""Pieces shared by the baselines: config base, RGB processor, policy base, encoders, LLM runner, diffusion."""
