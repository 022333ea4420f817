"""The Gymnasium environment of the paper; importing this package registers ``nogo/NoGo-v0`` (the paper's state),
``nogo/NoGoObserved-v0`` (as the agents observe it, ``observation=`` a layout) and ``nogo/RandomLayout-v0``
(a new random layout each episode, the ``nearest`` layout), each with its episode limit."""

import gymnasium

from nogo.envs.nogo_env import LAYOUT_MAX_STEPS, NoGoEnv
from nogo.envs.reward import RewardConfig, field_reward, potential, step_reward
from nogo.scenario import Scenario

for _id, _entry, _limit in (("nogo/NoGo-v0", "nogo.envs.nogo_env:NoGoEnv", Scenario().max_steps),
                            ("nogo/NoGoObserved-v0", "nogo.rl.gym_env:observed_env", Scenario().max_steps),
                            ("nogo/RandomLayout-v0", "nogo.rl.gym_env:random_layout_env", LAYOUT_MAX_STEPS)):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry, max_episode_steps=_limit)

__all__ = ["NoGoEnv", "RewardConfig", "field_reward", "potential", "step_reward"]
