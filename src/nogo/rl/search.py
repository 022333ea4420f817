"""DDPG and TD3 with an action search in the actor's update (``TrainConfig.action_search``).

The deterministic policy gradient moves the actor uphill on the critic from where it stands. Beside a zone
the critic has two modes, turn left or turn right, with a valley between them (straight on enters the zone);
an actor on the wrong side follows the gradient to the turn limit of the wrong side and stays there, and
the exploration noise (a few degrees) never crosses a valley of tens of degrees. Here every gradient step is
followed by a search step: the critic is evaluated at ``action_search`` turns evenly spread over the whole
range; where the best of them beats the actor's own action by more than ``SEARCH_MARGIN``, the actor is
pulled towards it (least squares, the actor's optimiser). Where the actor is already in the best mode the
search changes nothing, and with ``action_search = 0`` the algorithms are Stable-Baselines3's own.
"""

from __future__ import annotations

import torch as th
import torch.nn.functional as F
from stable_baselines3 import DDPG, TD3

SEARCH_MARGIN = 0.05
"""How much (in the scaled reward's units, a goal bonus of about 1) the best searched action must beat the
actor's before the actor is pulled to it: the search corrects a wrong mode, not the fine choice within one."""


class ActionSearch:
    """Mixin for TD3-family algorithms: a search step after each gradient step of ``train``."""

    action_search: int = 0

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        super().train(gradient_steps, batch_size)
        if self.action_search <= 0:
            return
        k = int(self.action_search)
        for _ in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            obs = data.observations
            n = obs.shape[0]
            with th.no_grad():
                grid = th.linspace(-1.0, 1.0, k, dtype=obs.dtype)
                q = self.critic.q1_forward(obs.repeat_interleave(k, dim=0), grid.repeat(n)[:, None]).view(n, k)
                best_q, best = q.max(dim=1)
                own = self.critic.q1_forward(obs, self.actor(obs))[:, 0]
                wrong = best_q > own + SEARCH_MARGIN
            if not wrong.any():
                continue
            loss = F.mse_loss(self.actor(obs[wrong]), grid[best[wrong]][:, None])
            self.actor.optimizer.zero_grad()
            loss.backward()
            self.actor.optimizer.step()


class SearchDDPG(ActionSearch, DDPG):
    """DDPG (Stable-Baselines3's) with the action search of :class:`ActionSearch`."""


class SearchTD3(ActionSearch, TD3):
    """TD3 (Stable-Baselines3's) with the action search of :class:`ActionSearch`."""
