"""Reinforcement learning: configs, observations, the vec env, rollouts, agent files and training."""
