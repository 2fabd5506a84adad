"""SAC (stable-baselines3) on the privileged state observation of one task."""
