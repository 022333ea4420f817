"""NoGoEnv: the paper's reset and step functions (its section "Modeling the environment") as a Gymnasium env."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from nogo.envs.reward import RewardConfig, step_reward
from nogo.errors import ScenarioError
from nogo.geometry import wrap_angle
from nogo.plan import EVENTS, first_events, segment_events
from nogo.scenario import Scenario, point_is_free


def advance(positions: np.ndarray, headings: np.ndarray, actions: np.ndarray, step_length: float):
    """Eqs. (6)-(7) for a batch: phi' = phi + A, then P' = P + T_s |V| [cos phi', sin phi'].

    Returns the new positions (N, 2) and headings (N,), wrapped to [-pi, pi) (cos and sin do not change).
    """
    phi = np.asarray(headings, dtype=float) + np.asarray(actions, dtype=float)
    step = step_length * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    return np.asarray(positions, dtype=float) + step, wrap_angle(phi)


def initial_headings(scenario: Scenario, starts: np.ndarray) -> np.ndarray:
    """Per start, the scenario's start heading, or by default the heading that points at the goal; wrapped
    to [-pi, pi). One function for the env and for batched rollouts, so both start identically."""
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    if scenario.start_heading is not None:
        return wrap_angle(np.full(len(starts), float(scenario.start_heading)))
    d = np.asarray(scenario.goal, dtype=float) - starts
    return wrap_angle(np.arctan2(d[:, 1], d[:, 0]))


def initial_heading(scenario: Scenario, start) -> float:
    """:func:`initial_headings` for one start."""
    return float(initial_headings(scenario, start)[0])


class NoGoEnv(gym.Env):
    """A vehicle at constant speed turns to reach the destination without entering a no-go zone.

    ## Action Space
    ``Box(-max_turn, max_turn, (1,), float64)``: the heading change A = delta phi, radians (default bound 30
    degrees per step, ``Scenario.max_turn``; larger actions are clipped).

    ## Observation Space
    ``Box(3,)`` float64: [x, y, phi], the paper's state; phi in radians, wrapped to [-pi, pi). The position
    bounds are the scenario's widened by one step, since the last position of an episode may lie outside.

    ## Dynamics
    The paper's eqs. (6)-(7): phi_{t+1} = phi_t + A_t, then the position advances T_s |V| along phi_{t+1}.

    ## Rewards
    Eq. (8) with Table 1's weights at the new position (see :mod:`nogo.envs.reward`), plus the terminal terms
    of :class:`RewardConfig` (zero by default, as in the paper).

    ## Starting State
    ``scenario.start`` (the specialised agent); with ``random_start=True`` (the general agent) a position drawn
    uniformly in the bounds, outside every zone and outside the goal's neighbourhood. ``reset(options=
    {"start": (x, y), "heading": phi})`` chooses either. The heading defaults to pointing at the goal
    (or ``scenario.start_heading`` where set).

    ## Episode End
    Terminated when the step's segment enters a zone (``info["event"] == "entered_zone"``), leaves the bounds
    (``"out_of_bounds"``) or passes within ``goal_radius`` of the goal (``"reached"``), whichever comes first
    along the segment; truncated after ``scenario.max_steps`` steps (``"timeout"``).
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: Scenario | None = None, reward: RewardConfig | None = None,
                 random_start: bool = False, render_mode: str | None = None):
        self.scenario = scenario or Scenario()
        self.reward_config = reward or RewardConfig()
        self.random_start = random_start
        self.render_mode = render_mode
        s, pad = self.scenario, self.scenario.step_length
        (x0, x1), (y0, y1) = s.bounds
        self.observation_space = spaces.Box(np.array([x0 - pad, y0 - pad, -math.pi]),
                                            np.array([x1 + pad, y1 + pad, math.pi]), dtype=np.float64)
        self.action_space = spaces.Box(-s.max_turn, s.max_turn, shape=(1,), dtype=np.float64)
        self.position = np.array(s.start, dtype=float)
        self.heading = initial_heading(s, s.start)
        self.n_steps = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        if "start" in options:
            start = _checked_start(self.scenario, options["start"])
        elif self.random_start:
            start = self.sample_start()
        else:
            start = self.scenario.start
        heading = options.get("heading")
        self.position = np.array(start, dtype=float)
        self.heading = initial_heading(self.scenario, start) if heading is None else float(wrap_angle(heading))
        self.n_steps = 0
        return self._observation(), {"position": tuple(self.position), "event": None}

    def sample_start(self) -> tuple[float, float]:
        """A start drawn uniformly in the bounds, outside every zone and the goal's neighbourhood."""
        s = self.scenario
        (x0, x1), (y0, y1) = s.bounds
        for _ in range(100_000):
            p = (float(self.np_random.uniform(x0, x1)), float(self.np_random.uniform(y0, y1)))
            if point_is_free(s, p) and math.dist(p, s.goal) > s.goal_radius:
                return p
        raise ScenarioError("zones", "no free start found in the bounds: the zones cover them")

    def step(self, action):
        a = float(np.clip(np.asarray(action, dtype=float).reshape(-1)[0], -self.scenario.max_turn,
                          self.scenario.max_turn))
        p0 = self.position
        p1, phi = advance(p0[None], np.array([self.heading]), np.array([a]), self.scenario.step_length)
        code, _ = first_events(segment_events(self.scenario, p0[None], p1))
        self.position, self.heading = p1[0], float(phi[0])
        self.n_steps += 1
        terminated = bool(code[0] >= 0)
        truncated = not terminated and self.n_steps >= self.scenario.max_steps
        reward = float(step_reward(self.reward_config, self.scenario, p1, [a], code, [truncated])[0])
        event = EVENTS[code[0]] if terminated else ("timeout" if truncated else None)
        info = {"position": tuple(self.position), "event": event, "action": a}
        return self._observation(), reward, terminated, truncated, info

    def _observation(self) -> np.ndarray:
        return np.array([self.position[0], self.position[1], self.heading], dtype=np.float64)


def _checked_start(scenario: Scenario, start) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in start)
    except (TypeError, ValueError):
        raise ScenarioError('options["start"]', f"expected (x, y), got {start!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ScenarioError('options["start"]', f"must be finite, got {start!r}")
    if not point_is_free(scenario, (x, y)):
        raise ScenarioError('options["start"]', f"{[x, y]} is inside a zone or outside the bounds")
    return (x, y)
