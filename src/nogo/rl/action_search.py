"""DDPG and TD3 with an action search in the actor's update (``TrainConfig.action_search``).

The deterministic policy gradient moves the actor uphill on the critic from where it stands. Beside a zone
the critic has two modes, turn left or turn right, with a valley between them (straight on enters the zone);
an actor on the wrong side follows the gradient to the turn limit of the wrong side and stays there, and
the exploration noise (a few degrees) never crosses a valley of tens of degrees. Here each actor update also
searches: the critic is evaluated, at the batch's states, at ``action_search`` turns evenly spread over the
whole range; where the best of them beats the actor's own action by more than ``SEARCH_MARGIN``, a least
squares pull towards it (averaged over those states) is added to the actor's loss -Q(s, actor(s)). Where the
actor is already in the best mode the search adds nothing. The critic's update is Stable-Baselines3's TD3
update unchanged, and with ``action_search = 0`` ``train`` is Stable-Baselines3's own.
"""

from __future__ import annotations

import torch as th
import torch.nn.functional as F
from stable_baselines3 import DDPG, TD3
from stable_baselines3.common.utils import polyak_update

SEARCH_MARGIN = 0.05
"""How much (in the scaled reward's units, a goal bonus of about 1) the best searched action must beat the
actor's before the actor is pulled to it: the search corrects a wrong mode, not the fine choice within one."""


class ActionSearch:
    """Mixin for TD3-family algorithms: ``train`` with the search in the actor's loss."""

    action_search: int = 0

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        if self.action_search <= 0:
            return super().train(gradient_steps, batch_size)
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])
        grid = th.linspace(-1.0, 1.0, int(self.action_search))
        for _ in range(gradient_steps):
            self._n_updates += 1
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = getattr(data, "discounts", None)
            discounts = self.gamma if discounts is None else discounts
            with th.no_grad():  # TD3's target (DDPG: no target noise, one critic)
                noise = data.actions.clone().data.normal_(0, self.target_policy_noise)
                noise = noise.clamp(-self.target_noise_clip, self.target_noise_clip)
                next_actions = (self.actor_target(data.next_observations) + noise).clamp(-1, 1)
                next_q = th.cat(self.critic_target(data.next_observations, next_actions), dim=1)
                next_q, _ = th.min(next_q, dim=1, keepdim=True)
                target_q = data.rewards + (1 - data.dones) * discounts * next_q
            critic_loss = sum(F.mse_loss(q, target_q) for q in self.critic(data.observations, data.actions))
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()
            if self._n_updates % self.policy_delay:
                continue
            obs = data.observations
            actions = self.actor(obs)
            own = self.critic.q1_forward(obs, actions)
            loss = -own.mean()
            with th.no_grad():
                n, k = obs.shape[0], grid.numel()
                q = self.critic.q1_forward(obs.repeat_interleave(k, dim=0), grid.repeat(n)[:, None]).view(n, k)
                best_q, best = q.max(dim=1)
                wrong = best_q > own[:, 0] + SEARCH_MARGIN
            if wrong.any():
                loss = loss + F.mse_loss(actions[wrong], grid[best[wrong]][:, None])
            self.actor.optimizer.zero_grad()
            loss.backward()
            self.actor.optimizer.step()
            polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
            polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
            polyak_update(self.critic_batch_norm_stats, self.critic_batch_norm_stats_target, 1.0)
            polyak_update(self.actor_batch_norm_stats, self.actor_batch_norm_stats_target, 1.0)


class SearchDDPG(ActionSearch, DDPG):
    """DDPG (Stable-Baselines3's) with the action search of :class:`ActionSearch`."""


class SearchTD3(ActionSearch, TD3):
    """TD3 (Stable-Baselines3's) with the action search of :class:`ActionSearch`."""
