"""The Gymnasium environment of the paper; importing this package registers ``nogo/NoGo-v0``."""

import gymnasium

from nogo.envs.nogo_env import NoGoEnv
from nogo.envs.reward import RewardConfig, field_reward, potential, step_reward

if "nogo/NoGo-v0" not in gymnasium.registry:
    gymnasium.register(id="nogo/NoGo-v0", entry_point="nogo.envs.nogo_env:NoGoEnv")

__all__ = ["NoGoEnv", "RewardConfig", "field_reward", "potential", "step_reward"]
