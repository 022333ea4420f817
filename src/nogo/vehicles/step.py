"""The paper's step vehicle: its dynamics (eqs. 6-7), initial headings, start sampling, the observation the
networks see, and the one batched step-and-judge that the env, the vec env, agent rollouts and pursuit call.

A step turns the heading by the action A (clipped to +-``max_turn``), then moves ``speed * dt`` along the new
heading; the step's segment is judged by :func:`nogo.result.segment_events`, so a zone entered, the bounds left
or the goal's neighbourhood reached between two positions all end the episode. :func:`drive` runs many
closed-loop episodes at once and :func:`trajectory_plans` turns them into :class:`~nogo.result.Plan` s.

A second vehicle model (the continuous turn-limited vehicle) goes beside :class:`StepVehicle`; the callers
take the vehicle from :func:`step_vehicle` and do not change.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from nogo.errors import ScenarioError
from nogo.geometry import polyline_length, wrap_angle
from nogo.result import EVENTS, Plan, segment_events
from nogo.scenario import AUTO_HEADING, Scenario
from nogo.shortest.goal_graph import first_leg_headings

OBSERVATION_LAYOUT = "[(x - x_mid) / x_half, (y - y_mid) / y_half, phi / pi]"
"""What the network sees: the paper's state [x, y, phi], scaled by the bounds' centre and half-widths."""

Controller = Callable[[np.ndarray, np.ndarray, int], np.ndarray]
"""A closed-loop rule: (positions (n, 2), headings (n,), step index) -> heading changes (n,), radians."""


def advance(positions: np.ndarray, headings: np.ndarray, actions: np.ndarray, step_length: float):
    """Eqs. (6)-(7) for a batch: phi' = phi + A, then P' = P + T_s |V| [cos phi', sin phi'].

    Returns the new positions (N, 2) and headings (N,), wrapped to [-pi, pi) (cos and sin do not change).
    """
    phi = np.asarray(headings, dtype=float) + np.asarray(actions, dtype=float)
    step = step_length * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    return np.asarray(positions, dtype=float) + step, wrap_angle(phi)


def initial_headings(scenario: Scenario, starts: np.ndarray) -> np.ndarray:
    """Per start, the scenario's start heading: a number as it is, ``"auto"`` along the first leg of the
    free vehicle's exact shortest path from that start, or by default the heading that points at the goal;
    wrapped to [-pi, pi). One function for every caller, so all start identically."""
    return headings_by_rule(scenario, starts, scenario.start_heading)


def headings_by_rule(scenario: Scenario, starts: np.ndarray, rule: float | str | None) -> np.ndarray:
    """:func:`initial_headings` with ``rule`` in place of the scenario's ``start_heading``."""
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    if rule == AUTO_HEADING:
        return wrap_angle(first_leg_headings(scenario, starts))
    if rule is not None:
        return wrap_angle(np.full(len(starts), float(rule)))
    d = np.asarray(scenario.goal, dtype=float) - starts
    return wrap_angle(np.arctan2(d[:, 1], d[:, 0]))


def initial_heading(scenario: Scenario, start) -> float:
    """:func:`initial_headings` for one start."""
    return float(initial_headings(scenario, start)[0])


def fixed_start_heading(scenario: Scenario) -> float | None:
    """The start heading a planner with a free heading must keep: None where the scenario leaves it free
    (``start_heading`` absent), else the number, ``"auto"`` resolved from the scenario's start."""
    return None if scenario.start_heading is None else initial_heading(scenario, scenario.start)


def scale_observation(scenario: Scenario, positions: np.ndarray, headings: np.ndarray) -> np.ndarray:
    """The network's input for states [x, y, phi]: see :data:`OBSERVATION_LAYOUT`; shape (N, 3), float32."""
    (x0, x1), (y0, y1) = scenario.bounds
    pos = np.asarray(positions, dtype=float)
    out = np.empty((len(pos), 3), dtype=np.float32)
    out[:, 0] = (pos[:, 0] - (x0 + x1) / 2) / ((x1 - x0) / 2)
    out[:, 1] = (pos[:, 1] - (y0 + y1) / 2) / ((y1 - y0) / 2)
    out[:, 2] = np.asarray(headings, dtype=float) / math.pi
    return out


def sample_starts(scenario: Scenario, rng: np.random.Generator, n: int, near_zones: float = 0.0) -> np.ndarray:
    """n starts uniform in the bounds, outside every zone (and its edge) and outside the goal's neighbourhood;
    with ``near_zones`` > 0 that share of them is drawn instead from a ring three step lengths wide around a
    random zone, where starting headed into the zone is hardest."""
    (x0, x1), (y0, y1) = scenario.bounds
    centers = np.array([z.center for z in scenario.zones])
    radii = np.array([z.radius for z in scenario.zones])
    out = np.empty((0, 2))
    for _ in range(1000):
        p = np.column_stack([rng.uniform(x0, x1, 2 * n), rng.uniform(y0, y1, 2 * n)])
        if near_zones > 0:
            k = rng.integers(len(radii), size=2 * n)
            ang = rng.uniform(-np.pi, np.pi, 2 * n)
            dist = radii[k] + rng.uniform(0.0, 3 * scenario.step_length, 2 * n)
            ring = centers[k] + dist[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
            p = np.where((rng.uniform(size=2 * n) < near_zones)[:, None], ring, p)
            p = p[(p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)]
        free = (np.linalg.norm(p[:, None] - centers[None], axis=-1) > radii).all(axis=1)
        free &= np.linalg.norm(p - np.asarray(scenario.goal), axis=1) > scenario.goal_radius
        out = np.vstack([out, p[free]])
        if len(out) >= n:
            return out[:n]
    raise ScenarioError("zones", "no free start found in the bounds: the zones cover them")


def sample_headings(scenario: Scenario, rng: np.random.Generator, starts: np.ndarray,
                    random_share: float = 0.0, auto_share: float = 0.0) -> np.ndarray:
    """Start headings for training starts: :func:`initial_headings`, with ``random_share`` of them drawn
    uniformly in [-pi, pi) instead and ``auto_share`` of them along the first leg of the exact shortest path
    (the smart heading, ``"auto"``); the rng is not drawn from when both shares are 0, and the draws with
    ``auto_share`` 0 are those of ``random_share`` alone."""
    phi = initial_headings(scenario, starts)
    if random_share > 0 or auto_share > 0:
        u = rng.uniform(size=len(phi))
        if random_share > 0:
            phi = np.where(u < random_share, wrap_angle(rng.uniform(-np.pi, np.pi, len(phi))), phi)
        auto = np.flatnonzero((u >= random_share) & (u < random_share + auto_share))
        if len(auto):
            phi[auto] = headings_by_rule(scenario, np.atleast_2d(starts)[auto], AUTO_HEADING)
    return phi


@dataclass(frozen=True)
class StepOutcome:
    """One step of N vehicles: where they are now and what happened on the step's segment."""

    positions: np.ndarray
    """(N, 2) after the step."""
    headings: np.ndarray
    """(N,) after the step, wrapped to [-pi, pi)."""
    actions: np.ndarray
    """(N,) the heading changes applied, radians (clipped to +-max_turn)."""
    events: np.ndarray
    """(N,) index into :data:`nogo.result.EVENTS` of the first event on the segment, -1 where none."""
    event_t: np.ndarray
    """(N,) where along the segment it happened, in [0, 1]."""


@dataclass(frozen=True)
class Trajectories:
    """N closed-loop episodes of the step vehicle; arrays padded to the longest (nan / 0 after the end)."""

    positions: np.ndarray   # (N, T + 1, 2)
    actions: np.ndarray     # (N, T) radians
    n_steps: np.ndarray     # (N,) steps taken
    events: np.ndarray      # (N,) index into EVENTS, -1: ran out of steps
    event_t: np.ndarray     # (N,) where along the last step the event happened, in [0, 1]
    seconds: float

    @property
    def success(self) -> np.ndarray:
        return self.events == EVENTS.index("reached")


@dataclass(frozen=True)
class StepVehicle:
    """The paper's vehicle: steps of ``speed * dt`` after a heading change of at most ``max_turn``."""

    scenario: Scenario
    name = "step"

    def step(self, positions: np.ndarray, headings: np.ndarray, actions: np.ndarray) -> StepOutcome:
        """Clip the actions, advance (eqs. 6-7) and judge each step's segment; batched over N vehicles."""
        s = self.scenario
        a = np.clip(np.asarray(actions, dtype=float).reshape(-1), -s.max_turn, s.max_turn)
        p0 = np.asarray(positions, dtype=float)
        p1, phi1 = advance(p0, headings, a, s.step_length)
        code, t = segment_events(s, p0, p1)
        return StepOutcome(p1, phi1, a, code, t)

    def drive(self, controller: Controller, starts: np.ndarray, headings: np.ndarray | None,
              n_steps: int) -> Trajectories:
        """Run ``controller`` from every start together until each episode's first event (or ``n_steps``);
        only the episodes still running are stepped, so a start's path does not depend on the batch."""
        t0 = time.perf_counter()
        pos = np.array(np.atleast_2d(starts), dtype=float)
        phi = (initial_headings(self.scenario, pos) if headings is None
               else wrap_angle(np.asarray(headings, dtype=float)))
        n = len(pos)
        out_pos = np.full((n, n_steps + 1, 2), np.nan)
        out_pos[:, 0] = pos
        actions = np.zeros((n, n_steps))
        steps, events, event_t = np.zeros(n, dtype=int), np.full(n, -1), np.zeros(n)
        active = np.arange(n)
        for k in range(n_steps):
            if len(active) == 0:
                break
            o = self.step(pos[active], phi[active], controller(pos[active], phi[active], k))
            pos[active], phi[active] = o.positions, o.headings
            out_pos[active, k + 1] = o.positions
            actions[active, k] = o.actions
            steps[active] = k + 1
            ended = o.events >= 0
            events[active[ended]], event_t[active[ended]] = o.events[ended], o.event_t[ended]
            active = active[~ended]
        return Trajectories(out_pos, actions, steps, events, event_t, time.perf_counter() - t0)


def step_vehicle(scenario: Scenario) -> StepVehicle:
    """The vehicle the agents and the pursuit controller drive in ``scenario``."""
    return StepVehicle(scenario)


def trajectory_plans(traj: Trajectories, scenario: Scenario, method: str,
                     extra: Sequence[dict] | None = None) -> list[Plan]:
    """One Plan per episode (the one place rollouts become plans). Travel time is the paper's: steps x T_s
    to the step that reaches the goal's neighbourhood; ``details["time_to_neighbourhood"]`` is the exact
    instant inside that step. ``extra``: more details per episode."""
    plans = []
    per = traj.seconds / max(len(traj.n_steps), 1)
    for i in range(len(traj.n_steps)):
        k, code = int(traj.n_steps[i]), int(traj.events[i])
        pts = traj.positions[i, :k + 1]
        ok = code == EVENTS.index("reached")
        details = {"steps": k, "actions": traj.actions[i, :k],
                   "time_to_neighbourhood": (k - 1 + float(traj.event_t[i])) * scenario.dt if ok else math.nan,
                   **(extra[i] if extra is not None else {})}
        plans.append(Plan(method, pts, np.arange(k + 1) * scenario.dt, ok, EVENTS[code] if code >= 0 else "timeout",
                          polyline_length(pts), k * scenario.dt if ok else math.nan, per, details))
    return plans
