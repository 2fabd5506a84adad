"""CogVLA baseline: instruction-conditioned (FiLM) aggregation tokens and token pruning inside the LLM."""
