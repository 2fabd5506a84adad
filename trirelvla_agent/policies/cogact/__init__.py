"""CogACT baseline: a VLM's cognition token conditions a diffusion transformer over the action chunk."""
