"""The closed loop: at every control period (the scenario's ``dt``) the planner sees the zones known by then,
decides, and its wall-clock compute is charged against the period; a decision not ready in time is a deadline
miss: the vehicle goes on with what it had (its last path, or straight on) until the late decision lands, a
whole number of periods later, and no new decision starts meanwhile. Every step is judged against the zones'
motion by the one judge, and the whole path again at the end."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from nogo.errors import NogoError
from nogo.result import jsonable, judge_paths
from nogo.scenario import Scenario, check_steps, replace_unchecked
from nogo.simulation.deciders import Decider
from nogo.simulation.follow import arc, follow_curvature, step_action
from nogo.simulation.snapshot import snapshot
from nogo.validation import check_choice
from nogo.vehicles.step import advance, initial_heading
from nogo.zone import Zone

VEHICLES = ("step", "turn-limited")
clock = time.perf_counter
"""The wall clock each decision is timed by."""
HORIZON = 3.0
"""The default number of periods a run may take: this many times the straight line's, or the scenario's
``max_steps`` where that is more."""


@dataclass(frozen=True)
class SimulationConfig:
    """Options of a closed-loop run."""

    vehicle: Literal["step", "turn-limited"] = "step"
    """``step``: the paper's vehicle, turning by at most ``max_turn`` each period; ``turn-limited``: the
    continuous one, flying each period an arc no tighter than its turn radius (the step vehicle's heading
    change, made evenly over the period)."""
    steps: int | None = None
    """Periods before the run ends unreached; None: :data:`HORIZON` times the straight line's."""
    deadline: bool = True
    """Charge each decision's wall-clock compute against the period; False: every decision in time (the
    planners' paths without the clock). The first decision, at time 0, is made before the start (a plan
    before take-off) and is never late."""

    def __post_init__(self) -> None:
        check_choice("vehicle", self.vehicle, VEHICLES)
        check_steps(self.steps)
        if not isinstance(self.deadline, bool):
            raise NogoError(f"deadline must be True or False, got {self.deadline!r}")

    def periods(self, scenario: Scenario) -> int:
        """The run's number of periods."""
        if self.steps is not None:
            return self.steps
        straight = math.dist(scenario.start, scenario.goal) / scenario.step_length
        return max(scenario.max_steps, math.ceil(HORIZON * straight))


@dataclass(frozen=True)
class Run:
    """One closed-loop run."""

    scenario: str
    method: str
    vehicle: str
    success: bool
    reason: str
    """The judge's: ``reached``, ``entered_zone``, ``out_of_bounds`` or ``not_reached`` (periods ran out)."""
    points: np.ndarray
    """The vehicle's path (n, 2): to where it failed, or to the end of the step it arrived in."""
    times: np.ndarray
    """The time at each point (n,), seconds."""
    decision_seconds: np.ndarray
    """Wall-clock compute of each decision after the first (the one before the start)."""
    first_decision_seconds: float
    deadline_misses: int
    """Decisions that took longer than the period."""
    failed_decisions: int
    """Decisions that found nothing (the vehicle went on with what it had)."""
    period: float
    arrival_time: float = math.nan
    """When it reached the goal's neighbourhood, inside its last step (nan where it did not)."""
    details: dict[str, Any] = field(default_factory=dict)

    def decision_summary(self) -> dict[str, float]:
        """Median, 99th percentile and largest decision time, seconds."""
        d = self.decision_seconds
        if len(d) == 0:
            return {"median": math.nan, "p99": math.nan, "max": math.nan}
        return {"median": float(np.median(d)), "p99": float(np.percentile(d, 99)), "max": float(d.max())}

    def to_dict(self) -> dict[str, Any]:
        return jsonable({"scenario": self.scenario, "method": self.method, "vehicle": self.vehicle,
                         "success": self.success, "reason": self.reason, "arrival_time": self.arrival_time,
                         "points": self.points, "times": self.times,
                         "decision_seconds": self.decision_summary(), "decisions": len(self.decision_seconds),
                         "first_decision_seconds": self.first_decision_seconds,
                         "deadline_misses": self.deadline_misses, "failed_decisions": self.failed_decisions,
                         "period": self.period, **self.details})


def simulate(scenario: Scenario, method: str, options: dict[str, Any] | None = None,
             config: SimulationConfig | None = None, decider: Decider | None = None) -> Run:
    """Fly ``method`` (with its ``options``) in closed loop on ``scenario`` (a fresh decider per run, unless one
    is given)."""
    config = config or SimulationConfig()
    decider = decider or Decider(method, options, scenario, clocked=config.deadline)
    dt, turn_radius = scenario.dt, scenario.turning_radius
    pos = np.asarray(scenario.start, dtype=float)
    phi = initial_heading(replace_unchecked(scenario, zones=_frozen_at_start(scenario)), pos)
    points, times = [pos], [0.0]
    current, pending = None, None  # the decision in force; a late one and the period it lands
    seconds: list[float] = []
    misses = failed = 0
    for k in range(config.periods(scenario)):
        t = k * dt
        if pending is not None and k >= pending[1]:  # the late decision lands, and the next one starts
            current = pending[0] if pending[0] is not None or decider.rollout else current
            pending = None
        if pending is None:
            snap = snapshot(scenario, t, pos, phi, decider.predictive, grow=not decider.rollout)
            t0 = clock()
            out = decider.decide(snap, pos, phi, t)
            c = clock() - t0
            seconds.append(c)
            failed += out is None
            if config.deadline and c > dt and k > 0:
                misses += 1
                pending = (out, k + math.ceil(c / dt))
                if decider.rollout:
                    current = None  # a heading change is for its own period: straight on meanwhile
            elif out is not None or decider.rollout:
                current = out
        new, pos, phi = _fly(scenario, config.vehicle, decider.rollout, current, pos, phi, turn_radius)
        step_times = t + dt * np.arange(1, len(new) + 1) / len(new)
        verdict = _judge_step(scenario, t, points[-1], new, step_times - t)
        points.extend(new)
        times.extend(step_times)
        if decider.rollout and pending is None:
            current = None  # used once
        if verdict.reason != "not_reached":
            break
    return _finish(scenario, decider, config, np.array(points), np.array(times), seconds, misses, failed, dt)


def _fly(scenario: Scenario, vehicle: str, rollout: bool, current, pos: np.ndarray, phi: float,
         turn_radius: float):
    """One period of the vehicle: its new points (1 for the step vehicle, an arc's for the turn-limited one),
    position and heading."""
    if vehicle == "step":
        if rollout:
            action = 0.0 if current is None else current
        else:
            action = 0.0 if current is None else step_action(scenario, current, pos, phi)
        new_pos, new_phi = advance(pos[None], np.array([phi]), np.array([action]), scenario.step_length)
        return new_pos, new_pos[0], float(new_phi[0])
    if rollout:
        kappa = 0.0 if current is None else float(np.clip(current / scenario.step_length, -1 / turn_radius,
                                                          1 / turn_radius))
    else:
        kappa = 0.0 if current is None else follow_curvature(scenario, current, pos, phi, turn_radius)
    pts, new_phi = arc(scenario, pos, phi, kappa, scenario.step_length)
    return pts, pts[-1], new_phi


def _judge_step(scenario: Scenario, t: float, start: np.ndarray, new: np.ndarray, offsets: np.ndarray):
    """The judge's verdict on one period's segments, the zones taken where they are at its start time ``t``."""
    now = tuple(Zone(z.center_at(t), z.radius, z.velocity, z.appears_at - t) for z in scenario.zones)
    path = np.vstack([start, new])
    return judge_paths(replace_unchecked(scenario, zones=now), [path], stop_at_goal=True,
                       times=[np.concatenate([[0.0], offsets])])[0]


def _finish(scenario, decider, config, points, times, seconds, misses, failed, dt) -> Run:
    """The run, its whole path judged once more by the one judge and cut at its first event."""
    verdict = judge_paths(scenario, [points], stop_at_goal=True, times=[times])[0]
    arrival = math.nan
    if verdict.reason != "not_reached" and verdict.segment >= 0:
        k = verdict.segment
        a, b = points[k], points[k + 1]
        span = np.linalg.norm(b - a)
        u = 0.0 if span == 0 else float(np.linalg.norm(np.asarray(verdict.point) - a) / span)
        at = times[k] + u * (times[k + 1] - times[k])
        if verdict.success:  # the step it arrived in, flown whole (as a rollout's), and when it arrived
            points, times, arrival = points[:k + 2], times[:k + 2], float(at)
        else:  # to where it failed
            points, times = np.vstack([points[:k + 1], verdict.point]), np.concatenate([times[:k + 1], [at]])
    return Run(scenario.name, decider.label, config.vehicle, verdict.success, verdict.reason, points, times,
               np.array(seconds[1:]), seconds[0] if seconds else math.nan, misses, failed, dt, arrival)


def _frozen_at_start(scenario: Scenario) -> tuple[Zone, ...]:
    """The zones known at time 0, as they stand then (what the start heading's rule may look at)."""
    return tuple(Zone(z.center, z.radius) for z in scenario.zones if z.appears_at == 0.0)


__all__ = ["VEHICLES", "Run", "SimulationConfig", "simulate"]
