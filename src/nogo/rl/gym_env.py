"""The paper's env as the agents see it, for any RL library through ``gym.make``: :class:`NoGoEnv` with its
state turned into one of the observation layouts (:mod:`nogo.rl.observation`), on one scenario or on a new
random layout each episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from nogo.envs.nogo_env import NoGoEnv
from nogo.errors import NogoError
from nogo.layouts import LayoutDistribution
from nogo.rl.observation import check_observation, n_observations, observe


class ObservedEnv(gym.ObservationWrapper):
    """``env``'s [x, y, phi] as the layout ``observation`` of its current scenario, float32 in [-4, 4]."""

    def __init__(self, env: NoGoEnv, observation: str):
        super().__init__(env)
        self.layout = check_observation(observation)
        if env.unwrapped.layouts is not None and self.layout not in ("state", "nearest"):
            raise NogoError(f"observation {observation!r} grows with the zones: on random layouts use 'nearest'")
        self.observation_space = spaces.Box(-4.0, 4.0, shape=(n_observations(env.unwrapped.scenario, self.layout),),
                                            dtype=np.float32)

    def observation(self, state: np.ndarray) -> np.ndarray:
        return observe(self.env.unwrapped.scenario, state[None, :2], state[2:3], self.layout)[0]


def observed_env(observation: str = "zones", **kwargs) -> ObservedEnv:
    """``gym.make("nogo/NoGoObserved-v0", observation=..., scenario=..., ...)``: the other keywords are
    :class:`NoGoEnv`'s."""
    return ObservedEnv(NoGoEnv(**kwargs), observation)


def random_layout_env(layouts: LayoutDistribution | None = None, observation: str = "nearest",
                      **kwargs) -> ObservedEnv:
    """``gym.make("nogo/RandomLayout-v0")``: a new layout of ``layouts`` (the documented distribution by
    default) each episode, seen through the ``nearest`` layout."""
    return ObservedEnv(NoGoEnv(layouts=layouts or LayoutDistribution(), **kwargs), observation)
