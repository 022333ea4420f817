"""The learner and its environments built from a training config (SB3 model, vectorised env, exploration
noise), shared by training and by loading a saved agent."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

from nogo.rl.config import TrainConfig, algorithm_class
from nogo.rl.layout_vec_env import LayoutVecEnv
from nogo.rl.vec_env import NoGoVecEnv
from nogo.scenario import Scenario


def episode_length(scenario: Scenario, config: TrainConfig) -> int:
    """Training episode length: the config's, else the scenario's (twice that for a general or any-layout
    agent)."""
    return config.max_steps or scenario.max_steps * (1 if config.agent == "specialised" else 2)


def make_env(scenario: Scenario, config: TrainConfig, stage: int) -> NoGoVecEnv:
    if config.agent == "any-layout":
        return LayoutVecEnv(scenario, config.training_reward, config.n_envs, episode_length(scenario, config),
                            seed=config.seed + 1000 * stage, near_zones=config.near_zones,
                            observation=config.observation, retry_failures=config.retry_failures)
    return NoGoVecEnv(scenario, config.training_reward, config.n_envs, config.agent == "general",
                      episode_length(scenario, config), seed=config.seed + 1000 * stage,
                      near_zones=config.near_zones, random_headings=config.random_headings,
                      retry_failures=config.retry_failures, observation=config.observation,
                      auto_headings=config.auto_headings)


def make_noise(config: TrainConfig, max_turn: float):
    """Exploration noise of eq. (3), in the policy's [-1, 1] action units (SB3 rescales actions)."""
    if config.algo == "sac" or config.noise_deg == 0:
        return None
    sigma = np.array([math.radians(config.noise_deg) / max_turn])
    if config.noise == "ou":
        return OrnsteinUhlenbeckActionNoise(np.zeros(1), sigma)
    return NormalActionNoise(np.zeros(1), sigma)


def learner_settings(config: TrainConfig) -> dict[str, Any]:
    """The learner's settings that a resumed stage may change (set on the model as attributes)."""
    settings = dict(learning_starts=config.learning_starts, batch_size=config.batch_size, tau=config.tau,
                    gamma=config.gamma, action_search=config.action_search,
                    gradient_steps=max(1, round(config.n_envs / config.env_steps_per_update)))
    if config.policy_delay is not None:
        settings["policy_delay"] = config.policy_delay
    return settings


ATTRIBUTES = ("action_search", "policy_delay")
"""Learner settings that are attributes of the model, not arguments of its class (DDPG fixes its policy
delay at 1 in its constructor; the action search is nogo's)."""


def make_model(config: TrainConfig, env: NoGoVecEnv):
    algo = algorithm_class(config.algo)
    settings = learner_settings(config)
    attributes = {name: settings.pop(name) for name in ATTRIBUTES if name in settings}
    kwargs: dict[str, Any] = dict(
        learning_rate=config.learning_rate, buffer_size=config.buffer_size, train_freq=(1, "step"),
        policy_kwargs={"net_arch": list(config.net_arch)}, seed=config.seed, device="cpu", verbose=0, **settings)
    if config.algo != "sac":
        kwargs["action_noise"] = make_noise(config, env.scenario.max_turn)
    model = algo("MlpPolicy", env, **kwargs)
    for name, value in attributes.items():
        setattr(model, name, value)
    return model
