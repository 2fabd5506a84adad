"""Reinforcement-learning baselines on the privileged `state` observation (stable-baselines3 SAC and PPO)."""
