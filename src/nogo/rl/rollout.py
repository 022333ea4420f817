"""Deterministic rollouts of a trained policy: many starts at once, one policy forward per step for all.

The actor is evaluated in float64 numpy with a batch-independent contraction (``einsum`` without BLAS), so a
start gives bit-for-bit the same path alone or in a batch of thousands.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from nogo.envs.nogo_env import advance, initial_headings
from nogo.envs.reward import RewardConfig, step_reward
from nogo.geometry import polyline_length, wrap_angle
from nogo.plan import EVENTS, Plan, first_events, segment_events
from nogo.planners.exact import route_states, shortest_route
from nogo.rl.vec_env import scale_observation
from nogo.scenario import Scenario

ACTIVATIONS = {"ReLU": lambda h: np.maximum(h, 0.0), "Tanh": np.tanh, "Identity": lambda h: h}


@dataclass(frozen=True)
class NumpyPolicy:
    """An SB3 actor's deterministic action, a = low + (tanh(mlp(obs)) + 1) / 2 (high - low), in float64."""

    layers: tuple[tuple[np.ndarray, np.ndarray, str], ...]
    """(weight, bias, activation after it) per linear layer."""
    low: float
    high: float

    @classmethod
    def from_sb3(cls, model) -> NumpyPolicy:
        """Read the actor of a DDPG / TD3 (``actor.mu``) or SAC (``actor.latent_pi`` + ``actor.mu``) model."""
        import torch.nn as nn

        modules = []
        if hasattr(model.actor, "latent_pi"):  # SAC: mean of the squashed Gaussian
            modules = list(model.actor.latent_pi) + [model.actor.mu, nn.Tanh()]
        else:
            modules = list(model.actor.mu)
        layers = []
        for m in modules:
            if isinstance(m, nn.Linear):
                layers.append([m.weight.detach().double().numpy(), m.bias.detach().double().numpy(), "Identity"])
            elif type(m).__name__ in ACTIVATIONS:
                layers[-1][2] = type(m).__name__
            else:
                raise TypeError(f"cannot read actor layer {type(m).__name__}")
        if layers[-1][2] != "Tanh":
            raise TypeError("the actor must end in tanh")
        space = model.action_space
        return cls(tuple((w, b, a) for w, b, a in layers), float(space.low[0]), float(space.high[0]))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        h = np.asarray(obs, dtype=np.float64)
        for w, b, act in self.layers:
            h = ACTIVATIONS[act](np.einsum("ni,oi->no", h, w, optimize=False) + b)
        return self.low + (h[:, 0] + 1.0) / 2.0 * (self.high - self.low)


@dataclass(frozen=True)
class Rollouts:
    """N deterministic episodes; arrays padded to the longest."""

    positions: np.ndarray   # (N, T + 1, 2)
    actions: np.ndarray     # (N, T) radians
    rewards: np.ndarray     # (N, T) the paper's eq. (8), no terminal terms
    n_steps: np.ndarray     # (N,) steps taken
    events: np.ndarray      # (N,) index into EVENTS, -1: ran out of steps
    event_t: np.ndarray     # (N,) where along the last step the event happened, in [0, 1]
    seconds: float

    @property
    def success(self) -> np.ndarray:
        return self.events == 2

    @property
    def returns(self) -> np.ndarray:
        return self.rewards.sum(axis=1)


def rollout(policy, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None,
            n_steps: int | None = None, reward: RewardConfig | None = None) -> Rollouts:
    """Run the policy from every start together until each episode ends (or ``n_steps``)."""
    t0 = time.perf_counter()
    reward = reward or RewardConfig()
    pos = np.array(np.atleast_2d(starts), dtype=float)
    phi = initial_headings(scenario, pos) if headings is None else wrap_angle(np.asarray(headings, dtype=float))
    n, T = len(pos), n_steps or scenario.max_steps
    out_pos = np.full((n, T + 1, 2), np.nan)
    out_pos[:, 0] = pos
    actions, rewards = np.zeros((n, T)), np.zeros((n, T))
    steps, events, event_t = np.zeros(n, dtype=int), np.full(n, -1), np.zeros(n)
    active = np.arange(n)
    for k in range(T):
        if len(active) == 0:
            break
        a = np.clip(policy(scale_observation(scenario, pos[active], phi[active])), -scenario.max_turn,
                    scenario.max_turn)
        p1, phi1 = advance(pos[active], phi[active], a, scenario.step_length)
        code, t = first_events(segment_events(scenario, pos[active], p1))
        pos[active], phi[active] = p1, phi1
        out_pos[active, k + 1] = p1
        actions[active, k] = a
        rewards[active, k] = step_reward(reward, scenario, p1, a)
        steps[active] = k + 1
        ended = code >= 0
        events[active[ended]], event_t[active[ended]] = code[ended], t[ended]
        active = active[~ended]
    return Rollouts(out_pos, actions, rewards, steps, events, event_t, time.perf_counter() - t0)


def to_plans(r: Rollouts, scenario: Scenario, method: str = "ddpg", **details) -> list[Plan]:
    """One Plan per episode. Travel time is the paper's: steps x T_s to the step that reaches the goal's
    neighbourhood; ``details["time_to_neighbourhood"]`` is the exact instant inside that step."""
    plans = []
    per = r.seconds / max(len(r.n_steps), 1)
    for i in range(len(r.n_steps)):
        k = int(r.n_steps[i])
        pts = r.positions[i, :k + 1]
        code = int(r.events[i])
        reason = EVENTS[code] if code >= 0 else "timeout"
        ok = code == 2
        d = {"steps": k, "actions": r.actions[i, :k], "rewards": r.rewards[i, :k],
             "return": float(r.rewards[i, :k].sum()),
             "time_to_neighbourhood": (k - 1 + float(r.event_t[i])) * scenario.dt if ok else math.nan, **details}
        plans.append(Plan(method, pts, np.arange(k + 1) * scenario.dt, ok, reason, polyline_length(pts),
                          k * scenario.dt if ok else math.nan, per, d))
    return plans


def reference_return(scenario: Scenario, reward: RewardConfig | None = None) -> tuple[float, int]:
    """The return of eq. (8) along the exact optimal path, sampled one step length apart (chords) from the
    start, until a chord reaches the goal's neighbourhood; and the number of steps. The yardstick for
    reward thresholds (the paper's 12,000 and 18,000 depend on its unknown normalisation)."""
    reward = reward or RewardConfig()
    route = shortest_route(scenario)
    if route is None:
        return math.nan, 0
    s = np.arange(0.0, route.length + scenario.step_length, scenario.step_length)
    pts, _, _ = route_states(route, np.minimum(s, route.length))
    code, _ = first_events(segment_events(scenario, pts[:-1], pts[1:]))
    k = int(np.argmax(code == 2)) + 1 if (code == 2).any() else len(pts) - 1
    heading = np.arctan2(*(np.diff(pts[:k + 1], axis=0)[:, ::-1].T))
    phi0 = initial_headings(scenario, pts[:1])[0]
    actions = np.diff(np.concatenate([[phi0], heading]))
    actions = (actions + np.pi) % (2 * np.pi) - np.pi
    return float(step_reward(reward, scenario, pts[1:k + 1], actions).sum()), k
