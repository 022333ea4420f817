"""Lower bounds on the step vehicle's steps to the goal's neighbourhood: by length, and with the start heading's
turn."""

from __future__ import annotations

import math

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, segment_point_distance
from nogo.scenario import Scenario, Zone, replace_unchecked
from nogo.shortest.dubins import turn_limited_route
from nogo.shortest.goal_graph import closed_form
from nogo.shortest.oracle import exact_lengths, exact_lengths_to_neighbourhood
from nogo.shortest.visibility import PLANE


def steps_lower_bound(scenario: Scenario, points: np.ndarray) -> np.ndarray:
    """ceil((d - slack) / L) per point: no path of the step vehicle reaches the neighbourhood in fewer steps."""
    d = _length_bound(scenario, points)
    return np.maximum(np.ceil((d - _slack(scenario)) / scenario.step_length - 1e-9), 0.0)


def heading_steps_bound(scenario: Scenario, start, heading: float) -> int:
    """A lower bound on the steps from ``start`` headed ``heading`` that counts the turn: 0 where it does not
    apply. Smooth the vehicle's polyline between segment midpoints, with a virtual half step behind the
    start along its heading: each corner (a turn |d| <= max_turn between half steps of L / 2) becomes the arc
    tangent to both halves at their midpoints, of radius (L / 2) / tan(|d| / 2) >= r = (L / 2) / tan(max_turn
    / 2), no longer than the two halves and within delta = (L / 2) tan(max_turn / 4) of them (the corner's
    distance to the arc, the farthest the two curves get apart). So a path of n steps that reaches the
    neighbourhood clear of the zones gives a turn-limited path of radius r, from the point L / 2 behind the
    start with its heading, of length at most n L + L / 2, that reaches the disc of goal_radius + delta and
    stays clear of the zones shrunk by delta: n >= (D - L / 2) / L, D that path's exact shortest length
    (:func:`nogo.shortest.dubins.turn_limited_route`). That planner needs every zone at least r wide and is
    exact where no zone reaches into the disc, and the smoothed path is clear only of the zones the half step
    behind the start misses; so the zones that fail any of the three are left out, which can only shorten D
    (with none left, D is the open plane's turn-limited length: the heading's cost alone). The proof rests on
    that planner's optimality. The bounds are left out too (the smoothed path and the half step behind may
    leave them): the plane's length is the shorter. Where the heading is far from the free path's first leg,
    it is much tighter than :func:`steps_lower_bound`."""
    length, turn = scenario.step_length, scenario.max_turn
    rho = length / 2 / math.tan(turn / 2)
    delta = length / 2 * math.tan(turn / 4) + 10 * ZONE_TOLERANCE
    back = np.asarray(start, dtype=float) - length / 2 * np.array([math.cos(heading), math.sin(heading)])
    if rho <= 1e-9 * length:
        return 0
    reach = scenario.goal_radius + delta
    zones = tuple(Zone(z.center, z.radius - delta) for z in scenario.zones
                  if z.radius - delta >= rho and math.dist(z.center, scenario.goal) > z.radius - delta + reach
                  and segment_point_distance(back, start, np.array([z.center], dtype=float))[0, 0] >= z.radius)
    relaxed = replace_unchecked(scenario, start=(float(back[0]), float(back[1])), start_heading=float(heading),
                                zones=zones, goal_radius=reach, turn_radius=rho, bounds=PLANE)
    route, exact = turn_limited_route(relaxed, float(heading), "neighbourhood")
    if route is None or not exact:
        return 0  # "no route" from that planner is not a proof
    d = route.length * (1 - 1e-9) - _slack(scenario)
    return max(math.ceil((d - length / 2) / length - 1e-9), 0)


def _slack(scenario: Scenario) -> float:
    return 10 * ZONE_TOLERANCE * len(scenario.zones)


def _length_bound(scenario: Scenario, points: np.ndarray) -> np.ndarray:
    """A lower bound of the length of any clear path from each point to the neighbourhood: one zone (inside the
    bounds), the exact length to it; several (or bounds that cut the zone), the exact length to the goal less
    goal_radius (where no zone reaches into the neighbourhood); else the straight distance; inf where the goal
    cannot be reached."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) == 0:
        return np.zeros(0)
    goal = np.asarray(scenario.goal, dtype=float)
    straight = np.maximum(np.linalg.norm(points - goal, axis=1) - scenario.goal_radius, 0.0)
    if not closed_form(scenario):  # several zones, or one the bounds cut: the graph, vectorised
        if any(math.dist(scenario.goal, z.center) <= z.radius + scenario.goal_radius for z in scenario.zones):
            return straight  # a zone reaches into the neighbourhood: the step below would not be clear
        # a clear path to the neighbourhood, then straight on inside it to the goal, is a path to the goal
        with np.errstate(invalid="ignore"):
            to_goal = exact_lengths(scenario, np.clip(points, -1e8, 1e8)) - scenario.goal_radius
        return np.where(np.isnan(to_goal), straight, np.maximum(to_goal, straight))
    z = scenario.zones[0]
    if math.dist(scenario.goal, z.center) ** 2 - z.radius**2 < scenario.goal_radius**2:
        return straight  # the closed form to the neighbourhood needs a straight last leg of goal_radius
    with np.errstate(invalid="ignore"):
        exact = exact_lengths_to_neighbourhood(scenario, np.clip(points, -1e8, 1e8))
    return np.where(np.isfinite(exact), np.maximum(exact, straight), straight)
