"""The one result type every planner returns (:class:`Plan`), and the one judge that checks any path against a
scenario on its segments (:func:`judge_path`, batched in :func:`judge_plans`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, box_corners, disc_limits, first_segment_events, polyline_length
from nogo.motion import moving_disc_entry_t, segment_times
from nogo.scenario import Scenario
from nogo.validation import check_choice

FAILURE_REASONS = ("entered_zone", "out_of_bounds", "timeout", "not_reached", "unreachable", "solver_failed",
                   "infeasible", "unknown", "turn_exceeded")
"""Reasons a plan can fail; ``solver_failed`` is followed by the solver's status, e.g. ``solver_failed: ...``.
``turn_exceeded``: a turn-limited optimiser's curve turns tighter than the turn radius between its nodes.
``infeasible`` comes with a proof that no path exists (the vehicle reference); ``unknown``: none was found and
none was proven impossible."""


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned path and how it fared; every planner returns one, re-checked by :func:`judge_plan`.

    Two plans are equal when every field is (arrays element by element, nan equal to nan); a plan hashes by
    its scalar fields, so equal plans hash alike.
    """

    method: str
    """The planner that made it: ``exact``, ``ps``, ``ddpg`` ..."""
    points: np.ndarray
    """The path as a polyline, shape (n, 2), length units; judged segment by segment."""
    times: np.ndarray
    """Time at each point, seconds, shape (n,)."""
    success: bool
    """True when the path reaches the goal's neighbourhood without entering a zone or leaving the bounds."""
    reason: str
    """``reached`` or one of :data:`FAILURE_REASONS`."""
    length: float
    """Length of the path, length units (the exact length for the exact planner, else the polyline's)."""
    travel_time: float
    """Time to reach the goal (or its neighbourhood), seconds; nan where not reached."""
    compute_seconds: float = 0.0
    """Wall-clock time the planner took, seconds."""
    details: dict[str, Any] = field(default_factory=dict)
    """Method-specific details (solver iterations, mesh, penetration, ...)."""

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Plan):
            return NotImplemented
        return (self._scalars() == other._scalars()
                and _same_array(self.points, other.points) and _same_array(self.times, other.times)
                and jsonable(self.details) == jsonable(other.details))

    def __hash__(self) -> int:
        return hash(self._scalars())

    def _scalars(self) -> tuple:
        nan_free = tuple(None if isinstance(v, float) and math.isnan(v) else v
                         for v in (self.length, self.travel_time, self.compute_seconds))
        return (self.method, bool(self.success), self.reason, *nan_free, np.shape(self.points))

    def to_dict(self, with_points: bool = True) -> dict[str, Any]:
        """A JSON-ready dict (nan becomes None)."""
        out = {
            "method": self.method, "success": bool(self.success), "reason": self.reason,
            "length": _json_float(self.length), "travel_time": _json_float(self.travel_time),
            "compute_seconds": _json_float(self.compute_seconds), "details": jsonable(self.details),
        }
        if with_points:
            out["points"] = jsonable(np.asarray(self.points))
            out["times"] = jsonable(np.asarray(self.times))
        return out


def _same_array(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))


@dataclass(frozen=True)
class Verdict:
    """What :func:`judge_path` found: the outcome and where along the path it happened."""

    success: bool
    reason: str
    segment: int
    """Index of the segment where the deciding event happened (-1 where none)."""
    point: tuple[float, float] | None
    """Where it happened."""


def judge_path(scenario: Scenario, points: np.ndarray, stop_at_goal: bool = True) -> Verdict:
    """Judge a polyline on its segments: entering a zone (open disc, less ``ZONE_TOLERANCE``), leaving the
    bounds or reaching the goal's neighbourhood (closed disc of ``goal_radius``) between samples all count.

    ``stop_at_goal=True`` (a rollout): the first event along the path decides; ``False`` (a complete path to
    the goal): any zone entry or exit fails it, and it succeeds when it ends inside the neighbourhood.
    """
    return judge_paths(scenario, [points], stop_at_goal)[0]


def judge_paths(scenario: Scenario, paths: Sequence[np.ndarray], stop_at_goal: bool = True,
                times: Sequence[np.ndarray | None] | None = None) -> list[Verdict]:
    """:func:`judge_path` for many polylines at once: all their segments in one vectorised test. Zones that
    move or appear are decided against their motion (:mod:`nogo.motion`), each path timed by its ``times``
    (where given and sound) or by its arc length at the scenario's speed."""
    polylines, clocks = [], []
    for k, points in enumerate(paths):
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0:
            raise ValueError(f"points must have shape (n, 2), got {pts.shape}")
        polylines.append(np.vstack([pts, pts]) if len(pts) == 1 else pts)
        clocks.append(None if times is None else times[k])
    finite = [bool(np.isfinite(p).all()) for p in polylines]
    judged = [p for p, ok in zip(polylines, finite, strict=False) if ok]
    dynamic = [z for z in scenario.zones if z.dynamic]
    if dynamic:
        timed = [segment_times(p, scenario.speed, c) for p, c, ok in zip(polylines, clocks, finite, strict=True)
                 if ok]
    verdicts: list[Verdict] = []
    if len(judged) == 1:  # one path (nogo.plan): its segments as they are
        pts = judged[0]
        code, t = segment_events(scenario, pts[:-1], pts[1:], with_goal=stop_at_goal)
        if dynamic:
            code, t = _moving_events(dynamic, pts[:-1], pts[1:], timed[0][:-1], timed[0][1:], code, t)
        hits = np.flatnonzero(code >= 0)
        first = int(hits[0]) if len(hits) else len(code)
        verdicts.append(_verdict(scenario, pts, stop_at_goal, pts[:-1], pts[1:], code, t, 0, first))
    elif judged:
        p0 = np.concatenate([p[:-1] for p in judged])
        p1 = np.concatenate([p[1:] for p in judged])
        code, t = segment_events(scenario, p0, p1, with_goal=stop_at_goal)
        if dynamic:
            code, t = _moving_events(dynamic, p0, p1, np.concatenate([c[:-1] for c in timed]),
                                     np.concatenate([c[1:] for c in timed]), code, t)
        offsets = np.cumsum([0] + [len(p) - 1 for p in judged])
        order = np.where(code >= 0, np.arange(len(code)), len(code))
        firsts = np.minimum.reduceat(order, offsets[:-1])
        for pts, off, first in zip(judged, offsets, firsts, strict=False):
            verdicts.append(_verdict(scenario, pts, stop_at_goal, p0, p1, code, t, int(off), int(first)))
    out = iter(verdicts)
    return [next(out) if ok else Verdict(False, "not_reached", -1, None) for ok in finite]


def _moving_events(zones, p0, p1, t0, t1, code, t) -> tuple[np.ndarray, np.ndarray]:
    """The segments' first events with the zones that move or appear added: an entry into one of them first
    where it comes before (or with) the event found so far."""
    code, t = np.array(code), np.array(t, dtype=float)
    for z in zones:
        s = moving_disc_entry_t(p0, p1, t0, t1, z.center, z.velocity, z.radius, z.appears_at)
        first = np.isfinite(s) & (s <= np.where(code >= 0, t, np.inf))
        code, t = np.where(first, 0, code), np.where(first, s, t)
    return code, t


def _verdict(scenario, pts, stop_at_goal, p0, p1, code, t, offset: int, first: int) -> Verdict:
    if first < offset + len(pts) - 1:
        where = p0[first] + t[first] * (p1[first] - p0[first])
        reason = EVENTS[code[first]]
        return Verdict(reason == "reached", reason, first - offset, (float(where[0]), float(where[1])))
    end = pts[-1]
    if not stop_at_goal and math.dist(end, scenario.goal) <= scenario.goal_radius:
        return Verdict(True, "reached", len(pts) - 2, (float(end[0]), float(end[1])))
    return Verdict(False, "not_reached", -1, None)


EVENTS = ("entered_zone", "out_of_bounds", "reached")
"""What can happen on a segment, in the order that breaks ties (a failure before reaching)."""


def segment_events(scenario: Scenario, p0: np.ndarray, p1: np.ndarray, with_goal: bool = True) -> tuple:
    """For N segments p0 -> p1, the first event of each: its index into :data:`EVENTS` (-1 where none) and the
    t in [0, 1] where it happens, arrays (N,) (:func:`nogo.geometry.first_segment_events`).

    A zone is entered when the segment comes closer than ``radius - ZONE_TOLERANCE`` to its centre; the goal
    is reached when it comes within ``goal_radius`` (inclusive). The zones and the goal are tested in one
    call (the goal as the last, closed disc).
    """
    p0, p1 = np.atleast_2d(np.asarray(p0, dtype=float)), np.atleast_2d(np.asarray(p1, dtype=float))
    compiled = _BACKEND["compiled"]
    if compiled is not None:
        return compiled(np.ascontiguousarray(p0), np.ascontiguousarray(p1), *judge_arrays(scenario, with_goal))
    return first_segment_events(p0, p1, *judge_arrays(scenario, with_goal))


JUDGE_BACKENDS = ("numpy", "compiled")
"""How the judge runs its one arithmetic: ``numpy`` on arrays (the default), or ``compiled`` by numba a
segment at a time (one path in microseconds; :mod:`nogo.kernels`), the same answers bit for bit."""
_BACKEND: dict[str, Any] = {"compiled": None}


def set_judge_backend(name: str) -> None:
    """Run the judge of this process with backend ``name`` (:data:`JUDGE_BACKENDS`); ``compiled`` needs numba."""
    check_choice("judge backend", name, JUDGE_BACKENDS)
    if name == "compiled":
        from nogo.kernels import first_segment_events as compiled  # numba: compiled once, cached
        _BACKEND["compiled"] = compiled
    else:
        _BACKEND["compiled"] = None


def judge_backend() -> str:
    """The judge's backend in this process (:func:`set_judge_backend`)."""
    return "numpy" if _BACKEND["compiled"] is None else "compiled"


@lru_cache(maxsize=256)
def judge_arrays(scenario: Scenario, with_goal: bool = True) -> tuple:
    """What the judge tests, as :func:`nogo.geometry.first_segment_events` takes it, cached per scenario: the
    discs' centres, radii and limits (the zones that neither move nor appear at ``radius - ZONE_TOLERANCE``,
    open, then, ``with_goal``, the goal's neighbourhood of ``goal_radius``, closed), the number of zones, and
    the corners of the bounds."""
    zones = [(z.center, z.radius - ZONE_TOLERANCE) for z in scenario.zones if not z.dynamic]
    discs = [*zones, (scenario.goal, scenario.goal_radius)] if with_goal else zones
    centers = np.array([c for c, _ in discs], dtype=float).reshape(-1, 2)
    radii = np.array([r for _, r in discs], dtype=float)
    limit = disc_limits(radii, np.arange(len(discs)) >= len(zones))
    out = (centers, radii, limit, len(zones), *box_corners(scenario.bounds))
    for a in out:
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    return out


def judge_plan(scenario: Scenario, plan: Plan, stop_at_goal: bool = False) -> Plan:
    """Re-check a planner's plan with :func:`judge_path`; no planner grades itself.

    A plan the planner calls successful but the judge does not becomes a failure with the judge's reason;
    a plan the planner already calls failed keeps the planner's reason. The verdict goes into ``details``.
    """
    return judge_plans(scenario, [plan], stop_at_goal)[0]


def judge_plans(scenario: Scenario, plans: Sequence[Plan], stop_at_goal: bool = False) -> list[Plan]:
    """:func:`judge_plan` for many plans (of one scenario but any starts), judged in one batch."""
    verdicts = judge_paths(scenario, [p.points for p in plans], stop_at_goal, [p.times for p in plans])
    return [_apply_verdict(p, v) for p, v in zip(plans, verdicts, strict=False)]


def _apply_verdict(plan: Plan, verdict: Verdict) -> Plan:
    """The judge's verdict on a plan that claims success; and on every plan whose start is itself outside the
    bounds (``out_of_bounds`` at the start, whatever the planner's own reason: a PS solve from there is of a
    problem whose nodes the bounds exclude, so its reason says nothing about the start)."""
    details = dict(plan.details, judge={"reason": verdict.reason, "segment": verdict.segment,
                                        "point": verdict.point})
    at_start = verdict.reason == "out_of_bounds" and verdict.segment == 0 and \
        verdict.point is not None and tuple(verdict.point) == tuple(map(float, plan.points[0]))
    if (plan.success or at_start) and not verdict.success:
        details["planner_reason"] = plan.reason
        return _changed(plan, success=False, reason=verdict.reason, travel_time=math.nan, details=details)
    return _changed(plan, details=details)


def _changed(plan: Plan, **changes: Any) -> Plan:
    """``dataclasses.replace`` for a Plan whose fields are already checked, without its cost (a map judges
    thousands)."""
    out = object.__new__(Plan)
    out.__dict__.update(plan.__dict__, **changes)
    return out


def failed_plan(method: str, scenario: Scenario, reason: str, compute_seconds: float = 0.0,
                **details: Any) -> Plan:
    """A failed plan with no path beyond the start."""
    start = np.array([scenario.start], dtype=float)
    return Plan(method, start, np.zeros(1), False, reason, math.nan, math.nan, compute_seconds, details)


AT_GOAL = 1e-9
"""A start this close to the goal, relative to the layout's scale, is at the goal: its plan is the trivial one."""


def at_goal(scenario: Scenario, points) -> np.ndarray:
    """Which of ``points`` (N, 2) are at the goal (:data:`AT_GOAL`)."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    scale = max(1.0, *(abs(v) for v in scenario.goal), *(z.radius for z in scenario.zones))
    return np.hypot(*(p - np.asarray(scenario.goal, dtype=float)).T) <= AT_GOAL * scale


def trivial_plan(method: str, start, **details: Any) -> Plan:
    """The plan of a start at the goal, for every method alike: there already, a path of length 0, success."""
    points = np.array([start, start], dtype=float)
    return Plan(method, points, np.zeros(2), True, "reached", 0.0, 0.0, 0.0, {"trivial": True, **details})


def path_plan(method: str, points: np.ndarray, times: np.ndarray, compute_seconds: float = 0.0,
              length: float | None = None, **details: Any) -> Plan:
    """A plan for a complete path, to be judged; ``length`` defaults to the polyline's."""
    points = np.asarray(points, dtype=float)
    times = np.asarray(times, dtype=float)
    length = polyline_length(points) if length is None else float(length)
    return Plan(method, points, times, True, "reached", length, float(times[-1]), compute_seconds, details)


def _json_float(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def jsonable(value: Any) -> Any:
    """``value`` with numpy types made plain and non-finite floats made None, ready for json.dumps."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _json_float(value)
    return value
