"""The env the online RL agents (stable-baselines3 SAC and PPO) train on: one task, privileged `state` observations."""
