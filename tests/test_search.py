"""The action search of nogo.rl.action_search: on a critic with two modes and the actor on the lower one, plain DDPG
stays there (the policy gradient is zero at a local peak) and the search takes the actor to the higher one;
its settings are checked."""

import math

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch as th
from stable_baselines3.common.logger import configure

from nogo.errors import NogoError
from nogo.rl.config import TrainConfig
from nogo.rl.model import make_env, make_model
from nogo.scenario import Scenario


def two_modes(obs, actions):
    """A critic with a low peak at -0.9 and a high one at +0.5, a valley between (in scaled actions)."""
    a = actions[:, :1]
    return 0.3 * th.exp(-((a + 0.9) / 0.15) ** 2) + 1.0 * th.exp(-((a - 0.5) / 0.3) ** 2)


def actor_after_training(search: int) -> np.ndarray:
    """The actor's actions after gradient steps on the two-mode critic, from the lower peak."""
    config = TrainConfig(agent="general", learning_rate=1e-3, buffer_size=2000, n_envs=1, action_search=search)
    model = make_model(config, make_env(Scenario(), config, 0))
    model.set_logger(configure(folder=None, format_strings=[]))
    last = model.actor.mu[-2]
    with th.no_grad():  # every observation -> -0.9, the lower peak
        last.weight.zero_()
        last.bias.fill_(math.atanh(-0.9))
    rng = np.random.default_rng(0)
    for _ in range(300):
        obs = rng.uniform(-1, 1, (1, 3)).astype(np.float32)
        model.replay_buffer.add(obs, obs, rng.uniform(-1, 1, (1, 1)), np.zeros(1), np.zeros(1), [{}])
    model.critic.q1_forward = two_modes
    model.train(gradient_steps=400, batch_size=32)
    with th.no_grad():
        return model.actor(th.as_tensor(rng.uniform(-1, 1, (64, 3)), dtype=th.float32)).numpy()[:, 0]


@pytest.mark.slow  # two short trainings of an actor: about 2 s
def test_plain_ddpg_stays_on_the_lower_mode_and_the_search_leaves_it():
    assert np.abs(actor_after_training(0) + 0.9).max() < 0.05
    assert np.abs(actor_after_training(9) - 0.5).max() < 0.1


def test_action_search_settings():
    with pytest.raises(NogoError, match="action_search must be 0"):
        TrainConfig(action_search=1)
    with pytest.raises(NogoError, match="action_search must be 0"):
        TrainConfig(action_search=2.5)
    with pytest.raises(NogoError, match="not sac"):
        TrainConfig(algo="sac", action_search=9)
    assert TrainConfig(algo="td3", action_search=5).action_search == 5
