"""A reference controller for the paper's discrete vehicle (``method="pursuit"``): at every step, head along the
first leg of the exact shortest path from where the vehicle is, turning at most ``max_turn``.

Tried from each start as is and after k = 1 .. 4 steps of full left or full right turn (9 variants, all
batched); the first variant that reaches the goal is kept. A success is a real path of the vehicle (same
dynamics, same judge), so it proves the start feasible for the vehicle; a failure proves nothing, it only
says no path was found this way. Used as the reference of which starts *can* succeed.
"""

from __future__ import annotations

import math
import time

import numpy as np

from nogo.envs.nogo_env import advance, initial_headings
from nogo.geometry import ZONE_TOLERANCE, first_disc_entry, polyline_length, wrap_angle
from nogo.plan import EVENTS, Plan, first_events, segment_events
from nogo.planners.exact import shortest_route
from nogo.scenario import Scenario

VARIANTS = [(0, 0.0)] + [(k, side) for k in range(1, 5) for side in (1.0, -1.0)]
"""(steps of full turn first, side): +1 left, -1 right."""


def first_leg_headings(scenario: Scenario, positions: np.ndarray) -> np.ndarray:
    """Heading of the first leg of the exact shortest path from each position to the goal."""
    goal = np.asarray(scenario.goal, dtype=float)
    if len(scenario.zones) > 1:
        out = []
        for p in positions:
            s = _unchecked(scenario, p)
            route = shortest_route(s) if s is not None else None
            target = route.legs[0].b if route is not None and route.legs[0].zone < 0 else goal
            out.append(math.atan2(target[1] - p[1], target[0] - p[0]))
        return np.array(out)
    z = scenario.zones[0]
    c, r = np.asarray(z.center, dtype=float), z.radius
    straight = np.arctan2(goal[1] - positions[:, 1], goal[0] - positions[:, 0])
    blocked = np.isfinite(first_disc_entry(positions, np.broadcast_to(goal, positions.shape), c,
                                           r - ZONE_TOLERANCE)[:, 0])
    u, v = positions - c, goal - c
    d = np.maximum(np.linalg.norm(u, axis=1), r * (1 + 1e-12))
    # go round on the side of the smaller angle between centre->position and centre->goal
    side = np.sign(u[:, 0] * v[1] - u[:, 1] * v[0])
    side = np.where(side == 0, 1.0, side)
    base = np.arctan2(u[:, 1], u[:, 0]) + side * np.arccos(r / d)  # tangent point on the way round
    tangent = c + r * np.column_stack([np.cos(base), np.sin(base)])
    around = np.arctan2(tangent[:, 1] - positions[:, 1], tangent[:, 0] - positions[:, 0])
    return np.where(blocked, around, straight)


def _unchecked(scenario: Scenario, p):
    from nogo.planners.exact import _with_start_unchecked
    return _with_start_unchecked(scenario, p)


def pursue(scenario: Scenario, starts: np.ndarray, n_steps: int, variant: tuple[int, float]):
    """Batched rollouts of one variant; returns (positions (N, T+1, 2), steps (N,), events (N,))."""
    pos = np.array(np.atleast_2d(starts), dtype=float)
    phi = initial_headings(scenario, pos)
    n = len(pos)
    out = np.full((n, n_steps + 1, 2), np.nan)
    out[:, 0] = pos
    steps, events = np.zeros(n, dtype=int), np.full(n, -1)
    active = np.arange(n)
    for k in range(n_steps):
        if len(active) == 0:
            break
        if k < variant[0]:
            a = np.full(len(active), variant[1] * scenario.max_turn)
        else:
            want = first_leg_headings(scenario, pos[active])
            a = np.clip(wrap_angle(want - phi[active]), -scenario.max_turn, scenario.max_turn)
        p1, phi1 = advance(pos[active], phi[active], a, scenario.step_length)
        code, _ = first_events(segment_events(scenario, pos[active], p1))
        pos[active], phi[active] = p1, phi1
        out[active, k + 1] = p1
        steps[active] = k + 1
        ended = code >= 0
        events[active[ended]] = code[ended]
        active = active[~ended]
    return out, steps, events


class PursuitPlanner:
    """The reference controller as a planner; a rollout, judged as one (first event decides)."""

    method = "pursuit"
    stops_at_goal = True

    def __init__(self, steps: int | None = None):
        self.steps = steps

    def plan(self, scenario: Scenario) -> Plan:
        return self.plan_many(scenario, np.array([scenario.start]))[0]

    def plan_many(self, scenario: Scenario, starts: np.ndarray) -> list[Plan]:
        t0 = time.perf_counter()
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        n_steps = self.steps or scenario.max_steps
        best_pos, best_steps = None, None
        best_events, used = np.full(len(starts), -1), np.full(len(starts), -1)
        for j, variant in enumerate(VARIANTS):
            todo = np.flatnonzero(best_events != 2)
            if len(todo) == 0:
                break
            pos, steps, events = pursue(scenario, starts[todo], n_steps, variant)
            if best_pos is None:
                best_pos, best_steps, best_events, used = pos, steps, events, np.zeros(len(starts), dtype=int)
                continue
            won = events == 2
            best_pos[todo[won]], best_steps[todo[won]] = pos[won], steps[won]
            best_events[todo[won]], used[todo[won]] = 2, j
        per = (time.perf_counter() - t0) / len(starts)
        plans = []
        for i in range(len(starts)):
            k, code = int(best_steps[i]), int(best_events[i])
            pts = best_pos[i, :k + 1]
            ok = code == 2
            plans.append(Plan(self.method, pts, np.arange(k + 1) * scenario.dt, ok,
                              EVENTS[code] if code >= 0 else "timeout", polyline_length(pts),
                              k * scenario.dt if ok else math.nan, per,
                              {"steps": k, "variant": list(VARIANTS[int(used[i])])}))
        return plans
