"""Octo baseline (Octo Model Team 2024): block-causal transformer, readout tokens, diffusion action head."""
