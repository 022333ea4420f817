"""NoGoEnv: the paper's reset and step functions (its section "Modeling the environment") as a Gymnasium env."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from nogo.envs.render import frame
from nogo.envs.reward import RewardConfig, step_reward
from nogo.errors import NogoError, ScenarioError
from nogo.geometry import wrap_angle
from nogo.layouts import LayoutDistribution
from nogo.result import EVENTS
from nogo.scenario import Scenario, builtin_scenario, point_is_free, scenario_from_dict
from nogo.vehicles.step import initial_heading, sample_starts, step_vehicle

LAYOUT_MAX_STEPS = 80
"""Episode limit on a drawn layout: 4,000 length units at the paper's step, more than any layout of the box
needs (its diagonal is 1,697)."""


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
    uniformly in the bounds, outside every zone and outside the goal's neighbourhood
    (:func:`nogo.vehicles.step.sample_starts`). ``reset(options={"start": (x, y), "heading": phi})`` chooses either;
    other option keys, a start in a zone or a non-finite heading are refused. The heading defaults to pointing
    at the goal (or ``scenario.start_heading`` where set).

    ## Layouts
    With ``layouts`` (a :class:`nogo.layouts.LayoutDistribution`) each ``reset`` draws a new layout from it
    (the env's seed decides which), starting at its start, its episodes :data:`LAYOUT_MAX_STEPS` long.

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` is a frame of the bounds, zones, goal and path so far.

    ## Episode End
    Terminated when the step's segment enters a zone (``info["event"] == "entered_zone"``), leaves the bounds
    (``"out_of_bounds"``) or passes within ``goal_radius`` of the goal (``"reached"``), whichever comes first
    along the segment; truncated after ``scenario.max_steps`` steps (``"timeout"``). A step after the end, or a
    non-finite action, raises :class:`~nogo.errors.NogoError`: call ``reset()`` first.

    The step itself is :meth:`nogo.vehicles.step.StepVehicle.step`, the one the vec env, rollouts and pursuit use.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012 (Gymnasium reads a class attribute)

    def __init__(self, scenario: Scenario | str | dict | None = None, reward: RewardConfig | None = None,
                 random_start: bool = False, layouts: LayoutDistribution | None = None,
                 render_mode: str | None = None):
        if layouts is not None and not isinstance(layouts, LayoutDistribution):
            raise NogoError(f"layouts must be a nogo.layouts.LayoutDistribution, got {type(layouts).__name__}")
        if render_mode not in (None, "rgb_array"):
            raise NogoError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.layouts, self.render_mode = layouts, render_mode
        self.scenario = _env_scenario(scenario)
        if reward is not None and not isinstance(reward, RewardConfig):
            raise NogoError(f"reward must be a RewardConfig, got {type(reward).__name__} {reward!r}")
        if not isinstance(random_start, (bool, np.bool_)):
            raise NogoError(f"random_start must be True or False, got {random_start!r}")
        self.reward_config = reward or RewardConfig()
        self.random_start = bool(random_start)
        self.vehicle = step_vehicle(self.scenario)
        s, pad = self.scenario, self.scenario.step_length
        (x0, x1), (y0, y1) = s.bounds
        self.observation_space = spaces.Box(np.array([x0 - pad, y0 - pad, -math.pi]),
                                            np.array([x1 + pad, y1 + pad, math.pi]), dtype=np.float64)
        self.action_space = spaces.Box(-s.max_turn, s.max_turn, shape=(1,), dtype=np.float64)
        self.position = np.array(s.start, dtype=float)
        self.heading = initial_heading(s, s.start)
        self.n_steps = 0
        self.ended = True
        self.path = [self.position.copy()]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = _checked_options(options)
        if self.layouts is not None:  # a new layout each episode, with room to reach its goal
            drawn = self.layouts.draw(self.np_random)
            self.scenario = dataclasses.replace(drawn, max_steps=LAYOUT_MAX_STEPS)
            self.vehicle = step_vehicle(self.scenario)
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
        self.ended = False
        self.path = [self.position.copy()]
        return self._observation(), {"position": tuple(self.position), "event": None}

    def render(self):
        """The episode so far as an RGB array (:func:`nogo.envs.render.frame`); None without a render mode."""
        if self.render_mode != "rgb_array":
            return None
        return frame(self.scenario, np.array(self.path))

    def sample_start(self) -> tuple[float, float]:
        """A start drawn uniformly in the bounds, outside every zone and the goal's neighbourhood."""
        x, y = sample_starts(self.scenario, self.np_random, 1)[0]
        return (float(x), float(y))

    def step(self, action):
        if self.ended:
            raise NogoError("the episode has ended (terminated or truncated): call reset() before step()")
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.size != 1 or not np.isfinite(a).all():
            raise NogoError(f"the action must be one finite number of radians, got {action!r}")
        o = self.vehicle.step(self.position[None], np.array([self.heading]), a[:1])
        self.position, self.heading = o.positions[0], float(o.headings[0])
        self.path.append(self.position.copy())
        self.n_steps += 1
        code = o.events
        terminated = bool(code[0] >= 0)
        truncated = not terminated and self.n_steps >= self.scenario.max_steps
        self.ended = terminated or truncated
        reward = float(step_reward(self.reward_config, self.scenario, o.positions, o.actions, code,
                                   [truncated])[0])
        event = EVENTS[code[0]] if terminated else ("timeout" if truncated else None)
        info = {"position": tuple(self.position), "event": event, "action": float(o.actions[0])}
        return self._observation(), reward, terminated, truncated, info

    def _observation(self) -> np.ndarray:
        return np.array([self.position[0], self.position[1], self.heading], dtype=np.float64)


def _env_scenario(scenario) -> Scenario:
    """The env's scenario from a Scenario, a built-in scenario's name or a dict in the TOML layout."""
    if scenario is None:
        return Scenario()
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, str):
        return builtin_scenario(scenario)
    if isinstance(scenario, dict):
        return scenario_from_dict(scenario)
    raise NogoError(f"scenario must be a Scenario, a built-in name or a dict, got {type(scenario).__name__}")


def _checked_options(options) -> dict[str, Any]:
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise NogoError(f"reset options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - {"start", "heading"})
    if unknown:
        raise NogoError(f"unknown reset option {unknown[0]!r}; known: 'start', 'heading'")
    heading = options.get("heading")
    if heading is not None:
        try:
            heading = float(heading)
        except (TypeError, ValueError):
            raise NogoError(f'options["heading"] must be a number of radians, got {heading!r}') from None
        if not math.isfinite(heading):
            raise NogoError(f'options["heading"] must be finite, got {heading!r}')
    return options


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
