"""Deterministic rollouts of a trained policy: many starts at once, one policy forward per step for all, on
the step vehicle of :mod:`nogo.vehicles.step`; and the return the exact optimal path earns (the yardstick of reward
thresholds)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from nogo.envs.reward import RewardConfig, step_reward
from nogo.errors import NogoError
from nogo.geometry import ZONE_TOLERANCE, wrap_angle
from nogo.result import Plan, judge_arrays, segment_events, set_judge_backend
from nogo.rl.observation import OBSERVATIONS, n_observations, observation_params, observe
from nogo.rl.policy import NumpyPolicy
from nogo.scenario import Scenario
from nogo.shortest.oracle import shortest_route
from nogo.shortest.routes import route_states
from nogo.vehicles.step import Trajectories, initial_headings, step_vehicle, trajectory_plans


@dataclass(frozen=True)
class Rollouts:
    """N deterministic episodes of a policy, and the paper's eq. (8) reward of each step (no terminal terms)."""

    trajectories: Trajectories
    rewards: np.ndarray     # (N, T), 0 after the end

    @property
    def success(self) -> np.ndarray:
        return self.trajectories.success

    @property
    def n_steps(self) -> np.ndarray:
        return self.trajectories.n_steps

    @property
    def returns(self) -> np.ndarray:
        return self.rewards.sum(axis=1)


def rollout(policy, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None,
            n_steps: int | None = None, reward: RewardConfig | None = None) -> Rollouts:
    """Run the policy from every start until each episode ends (or ``n_steps``): a :class:`NumpyPolicy` by
    the compiled closed loop (one start or thousands, the same path), any other policy (a callable of
    observations, in the layout of its ``observation`` attribute, else the paper's state) by
    :meth:`nogo.vehicles.step.StepVehicle.drive`, stepping all starts together."""
    steps = n_steps or scenario.max_steps
    if isinstance(policy, NumpyPolicy):
        traj = compiled_rollout(policy, scenario, starts, headings, steps)
    else:
        observation = getattr(policy, "observation", "state")

        def controller(pos, phi, _k):
            return policy(observe(scenario, pos, phi, observation))

        traj = step_vehicle(scenario).drive(controller, starts, headings, steps)
    return Rollouts(traj, episode_rewards(traj, scenario, reward or RewardConfig()))


def compiled_rollout(policy: NumpyPolicy, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None,
                     n_steps: int) -> Trajectories:
    """The closed loop of :func:`nogo.rl.kernels.closed_loop`, then the one segment judge on every computed
    segment at once: each episode ends at its first event, as :meth:`~nogo.vehicles.step.StepVehicle.drive` ends it."""
    from nogo.kernels import first_segment_events  # numba: compiled once, cached
    from nogo.rl.kernels import closed_loop, end_at_first_event

    set_judge_backend("compiled")  # an agent's process judges its plans a segment at a time too

    t0 = time.perf_counter()
    pos0 = np.ascontiguousarray(np.atleast_2d(np.asarray(starts, dtype=float)))
    phi0 = (initial_headings(scenario, pos0) if headings is None
            else wrap_angle(np.asarray(headings, dtype=float)))
    loop, judge = _compiled_constants(scenario, policy.observation)
    if policy.n_inputs != loop[1]:
        raise NogoError(f"the agent's network takes {policy.n_inputs} inputs, but its {policy.observation!r} "
                        f"observation of scenario {scenario.name!r} has {loop[1]} (another number of zones)")
    positions, actions, computed, p0, p1 = closed_loop(
        *policy.packed, policy.low, policy.high, pos0, np.ascontiguousarray(phi0, dtype=float), int(n_steps), *loop)
    code, t = first_segment_events(p0, p1, *judge)
    steps, events, event_t = end_at_first_event(positions, actions, computed, code, t)
    return Trajectories(positions, actions, steps, events, event_t, time.perf_counter() - t0)


@lru_cache(maxsize=64)
def _compiled_constants(scenario: Scenario, observation: str) -> tuple[tuple, tuple]:
    """What the compiled rollout takes of a scenario, made once per scenario: the closed loop's arguments after
    the number of steps (the observation's layout and size, the scenario's numbers, and the limits that end
    an episode early, a margin beyond the judge's tolerance), and the judge's arrays."""
    (x0, x1), (y0, y1) = scenario.bounds
    mid_x, half_x, mid_y, half_y, goal, centers, radii, step_length = observation_params(scenario)
    margin = 10 * ZONE_TOLERANCE
    loop = (OBSERVATIONS.index(observation), n_observations(scenario, observation), mid_x, half_x, mid_y, half_y,
            float(scenario.max_turn), step_length, centers, radii, radii - margin, goal,
            scenario.goal_radius * (1 - 1e-9), x0 - margin, x1 + margin, y0 - margin, y1 + margin)
    return loop, judge_arrays(scenario)


def episode_rewards(traj: Trajectories, scenario: Scenario, reward: RewardConfig) -> np.ndarray:
    """Eq. (8) at each step's new position for its action (elementwise, so the same as step by step)."""
    out = np.zeros(traj.actions.shape)
    taken = np.arange(traj.actions.shape[1])[None, :] < traj.n_steps[:, None]
    out[taken] = step_reward(reward, scenario, traj.positions[:, 1:][taken], traj.actions[taken])
    return out


def to_plans(r: Rollouts, scenario: Scenario, method: str = "ddpg", **details) -> list[Plan]:
    """One Plan per episode, with its rewards and return in ``details``."""
    extra = [{"rewards": r.rewards[i, :k], "return": float(r.rewards[i, :k].sum()), **details}
             for i, k in enumerate(r.n_steps)]
    return trajectory_plans(r.trajectories, scenario, method, extra)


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
    code, _ = segment_events(scenario, pts[:-1], pts[1:])
    k = int(np.argmax(code == 2)) + 1 if (code == 2).any() else len(pts) - 1
    heading = np.arctan2(*(np.diff(pts[:k + 1], axis=0)[:, ::-1].T))
    phi0 = initial_headings(scenario, pts[:1])[0]
    actions = np.diff(np.concatenate([[phi0], heading]))
    actions = (actions + np.pi) % (2 * np.pi) - np.pi
    return float(step_reward(reward, scenario, pts[1:k + 1], actions).sum()), k
