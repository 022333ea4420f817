"""The exact planner: the oracle's shortest route (:mod:`nogo.shortest.oracle`) as a judged plan.

The derivation: the docs site, `derivations/exact.md`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, first_disc_entry, onto_disc
from nogo.planners.base import ConfiguredPlanner
from nogo.planners.path_options import PathOptions
from nogo.result import Plan, failed_plan, judge_paths, path_plan
from nogo.scenario import Scenario, with_start_unchecked
from nogo.shortest.goal_graph import closed_form, goal_graph
from nogo.shortest.oracle import (
    exact_length,
    exact_length_to_neighbourhood,
    exact_lengths,
    exact_lengths_to_neighbourhood,
    shortest_route,
    single_zone_lengths,
)
from nogo.shortest.routes import sample_route
from nogo.validation import check_number
from nogo.vehicles.step import initial_headings


@dataclass(frozen=True)
class ExactConfig(PathOptions):
    """Options of the exact planner."""

    arc_step: float = math.radians(2.0)
    """Largest angle between the samples of an arc, radians, in [1e-4, 0.5]. Arcs are drawn as the
    circumscribed polygon, whose edges are tangent to the circle, so no segment of the polyline cuts the zone."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_number("arc_step", self.arc_step, 1e-4, 0.5, low_open=False)


class ExactPlanner(ConfiguredPlanner, config=ExactConfig, method="exact"):
    """Shortest path around the zones for the free vehicle (the start heading plays no part), or for the
    turn-limited one; to the goal or to its neighbourhood."""

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        """One shortest path per start: one zone, the closed form and its polygon for all starts at once;
        several, the visibility graph per start; the turn-limited vehicle or the neighbourhood, per start."""
        if not self.config.is_default:
            return self._reference_plans(scenario, np.atleast_2d(np.asarray(starts, dtype=float)), headings)
        if closed_form(scenario):
            return self._single_zone_plans(scenario, np.atleast_2d(np.asarray(starts, dtype=float)))
        return self._graph_plans(scenario, np.atleast_2d(np.asarray(starts, dtype=float)))

    def _free_plan(self, scenario: Scenario) -> Plan:
        """One start: the route in scalar arithmetic (about 30 us with one zone); it can differ from the
        vectorised ``plan_many`` in the last bits of its length."""
        t0 = time.perf_counter()
        route = shortest_route(scenario)
        if route is None:
            return failed_plan(self.method, scenario, "unreachable", time.perf_counter() - t0)
        points, times = sample_route(route, scenario.speed, self.config.arc_step)
        if not closed_form(scenario) and not judge_paths(scenario, [points], stop_at_goal=False)[0].success:
            return self._graph_plans(scenario, np.array([scenario.start], dtype=float))[0]
        return path_plan(self.method, points, times, time.perf_counter() - t0, length=route.length,
                         n_arcs=sum(1 for leg in route.legs if leg.zone >= 0))

    def plan(self, scenario: Scenario) -> Plan:
        if not self.config.is_default:
            return self._reference_plans(scenario, np.array([scenario.start], dtype=float), None)[0]
        return self._free_plan(scenario)

    def _reference_plans(self, scenario: Scenario, starts: np.ndarray, headings) -> list[Plan]:
        """The vehicle's exact route per start, sampled; a path to the neighbourhood ends a hair inside it."""
        cfg, plans = self.config, []
        drives = cfg.drives
        turn_limited = drives.pins_heading
        heads = initial_headings(scenario, starts) if headings is None else np.asarray(headings, dtype=float)
        for start, heading in zip(starts, heads, strict=False):
            t0 = time.perf_counter()
            s = with_start_unchecked(scenario, start, float(heading) if turn_limited else None)
            route, exact = drives.route(s, float(heading), cfg.to)
            details = {"vehicle": cfg.vehicle, "to": cfg.to, "exact": exact}
            if turn_limited:
                details.update(initial_heading=float(heading), turn_radius=drives.turn_radius(scenario))
            if route is None:  # no route, or (not exact) none found in the bounds
                plans.append(failed_plan(self.method, s, "unreachable" if exact else "unknown",
                                         time.perf_counter() - t0, **details))
                continue
            points, times = sample_route(route, drives.on(scenario).speed, cfg.arc_step)
            if cfg.to == "neighbourhood" and len(points) > 1:
                points[-1] = onto_disc(points[-1], scenario.goal, scenario.goal_radius)
            plans.append(path_plan(self.method, points, times, time.perf_counter() - t0, length=route.length,
                                   n_arcs=sum(1 for leg in route.legs if leg.zone >= 0), **details))
        return plans

    def _single_zone_plans(self, scenario: Scenario, starts: np.ndarray) -> list[Plan]:
        """Straight where clear, else tangent - arc - tangent on the shorter side, the arc drawn as its
        circumscribed polygon (corners at (k + 1/2) step, at r / cos(step / 2)), as :func:`sample_route` draws
        a route; vectorised over the starts."""
        t0 = time.perf_counter()
        (cx, cy), r = scenario.zones[0].center, scenario.zones[0].radius
        c, goal, v = np.array([cx, cy]), np.asarray(scenario.goal, dtype=float), scenario.speed
        blocked = np.isfinite(first_disc_entry(starts, np.broadcast_to(goal, starts.shape), c,
                                               r - ZONE_TOLERANCE)[:, 0])
        u, g = starts - c, goal - c
        d_s, d_g = np.hypot(u[:, 0], u[:, 1]), math.hypot(g[0], g[1])
        base_s, base_g = np.arctan2(u[:, 1], u[:, 0]), math.atan2(g[1], g[0])
        best = None
        for side in (1.0, -1.0):  # counter-clockwise, clockwise around the zone
            a_s = base_s + side * np.arccos(np.minimum(r / np.maximum(d_s, r), 1.0))
            a_g = base_g - side * math.acos(min(r / d_g, 1.0))
            turn = side * np.mod(side * (a_g - a_s), 2 * math.pi)
            t_s = c + r * np.column_stack([np.cos(a_s), np.sin(a_s)])
            t_g = c + r * np.column_stack([np.cos(a_s + turn), np.sin(a_s + turn)])
            l_s, l_g = np.linalg.norm(starts - t_s, axis=1), np.linalg.norm(goal - t_g, axis=1)
            length = l_s + r * np.abs(turn) + l_g
            if best is None:
                best = [a_s, turn, t_s, t_g, l_s, length]
            else:
                shorter = length < best[5]
                best = [np.where(shorter[:, None] if x.ndim == 2 else shorter, y, x)
                        for x, y in zip(best, [a_s, turn, t_s, t_g, l_s, length], strict=False)]
        a_s, turn, t_s, t_g, l_s, _ = best
        lengths = single_zone_lengths(starts, goal, c, r)  # the closed form exact_lengths gives, to the bit
        step_n = np.maximum(1, np.ceil(np.abs(turn) / self.config.arc_step)).astype(int)
        paths = []
        for i in range(len(starts)):
            if not blocked[i]:
                points, times = np.array([starts[i], goal]), np.array([0.0, lengths[i] / v])
                n_arcs = 0
            else:
                m, step = step_n[i], turn[i] / step_n[i]
                k = np.arange(m) + 0.5
                ang = a_s[i] + k * step
                reach = r / math.cos(step / 2)
                points, times = np.empty((m + 4, 2)), np.empty(m + 4)
                points[0], points[1], points[-2], points[-1] = starts[i], t_s[i], t_g[i], goal
                points[2:-2, 0], points[2:-2, 1] = cx + reach * np.cos(ang), cy + reach * np.sin(ang)
                times[0], times[1], times[-2], times[-1] = 0.0, l_s[i], l_s[i] + r * abs(turn[i]), lengths[i]
                times[2:-2] = l_s[i] + r * abs(step) * k
                times /= v
                n_arcs = 1
            paths.append((points, times, float(lengths[i]), n_arcs))
        per = (time.perf_counter() - t0) / len(starts)
        return [path_plan(self.method, pts, tms, per, length=length, n_arcs=arcs) for pts, tms, length, arcs in paths]

    def _graph_plans(self, scenario: Scenario, starts: np.ndarray) -> list[Plan]:
        """Several zones: every start's route from one join of the goal's graph, sampled, judged as a batch;
        a corner of one zone's polygon may graze a neighbouring zone, so those are sampled finer and again."""
        t0 = time.perf_counter()
        routes = goal_graph(scenario).routes(starts)
        per = (time.perf_counter() - t0) / max(len(starts), 1)
        plans: list[Plan | None] = [None] * len(starts)
        todo = [k for k, r in enumerate(routes) if r is not None]
        for k, r in enumerate(routes):
            if r is None:
                plans[k] = failed_plan(self.method, with_start_unchecked(scenario, starts[k], None), "unreachable", per)
        step = self.config.arc_step
        for attempt in range(3):
            sampled = {k: sample_route(routes[k], scenario.speed, step) for k in todo}
            verdicts = judge_paths(scenario, [sampled[k][0] for k in todo], stop_at_goal=False)
            left = []
            for k, v in zip(todo, verdicts, strict=False):
                if v.success or attempt == 2:
                    points, times = sampled[k]
                    plans[k] = path_plan(self.method, points, times, per, length=routes[k].length,
                                         n_arcs=sum(1 for leg in routes[k].legs if leg.zone >= 0))
                else:
                    left.append(k)
            todo, step = left, step / 16
            if not todo:
                break
        return plans


__all__ = ["ExactConfig", "ExactPlanner", "exact_length", "exact_length_to_neighbourhood", "exact_lengths",
           "exact_lengths_to_neighbourhood", "shortest_route"]
