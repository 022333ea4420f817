"""The exact oracle: the free vehicle's shortest route and length, to the goal or to its neighbourhood, and the
turn-limited vehicle's route (:mod:`nogo.shortest.dubins`); geometry every package may ask, no planner."""

from __future__ import annotations

import math

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, first_disc_entry
from nogo.scenario import Scenario, check_starts, with_start_unchecked
from nogo.shortest.goal_graph import closed_form, goal_graph
from nogo.shortest.routes import TWO_PI, Leg, Route, chord_clear, cut_route, tangent_angle


def shortest_route(scenario: Scenario) -> Route | None:
    """The exact shortest route, or None when the goal cannot be reached."""
    start, goal = scenario.start, scenario.goal
    if all(chord_clear(start, goal, z.center, z.radius - ZONE_TOLERANCE) for z in scenario.zones):
        d = math.dist(start, goal)
        return Route((Leg(-1, start, start, goal, d),), d, scenario.zones)
    if closed_form(scenario):
        return _single_zone_route(scenario)
    return goal_graph(scenario).route(start)


def exact_length(scenario: Scenario) -> float:
    """Exact shortest length from start to goal (inf when unreachable)."""
    route = shortest_route(scenario)
    return math.inf if route is None else route.length


def exact_lengths(scenario: Scenario, starts: np.ndarray) -> np.ndarray:
    """Exact shortest lengths to the goal from many starts at once, shape (N,); nan for a start inside a zone,
    inf where unreachable. One zone: closed form, vectorised; several: the graph per start."""
    starts = check_starts(starts)
    centers = np.array([z.center for z in scenario.zones])
    radii = np.array([z.radius for z in scenario.zones])
    inside = (np.linalg.norm(starts[:, None, :] - centers[None], axis=-1) <= radii[None]).any(axis=1)
    if closed_form(scenario):
        lengths = single_zone_lengths(starts, np.asarray(scenario.goal, float), centers[0], radii[0])
    else:
        lengths = np.full(len(starts), np.nan)
        lengths[~inside] = goal_graph(scenario).lengths(starts[~inside])
    return np.where(inside, np.nan, lengths)


def single_zone_lengths(starts: np.ndarray, goal: np.ndarray, center: np.ndarray, r: float) -> np.ndarray:
    """Tangent - arc - tangent length where the straight line is blocked, else the straight distance."""
    blocked = np.isfinite(first_disc_entry(starts, np.broadcast_to(goal, starts.shape), center,
                                           r - ZONE_TOLERANCE)[:, 0])
    u, v = starts - center, goal - center
    d_s, d_g = np.linalg.norm(u, axis=1), float(np.linalg.norm(v))
    theta = np.arctan2(np.abs(u[:, 0] * v[1] - u[:, 1] * v[0]), u @ v)
    with np.errstate(invalid="ignore", divide="ignore"):
        around = round_length(d_s, d_g, theta, r)
    return np.where(blocked, around, np.linalg.norm(starts - goal, axis=1))


def round_length(d_p, d_q, angle, r: float):
    """The length from two points at distances d_p, d_q from a circle's centre, ``angle`` apart as seen from
    it, along the tangents to the circle and the arc between the tangent points: the shortest path round it
    where the straight line is blocked (an arc of ``angle`` less both tangents' angles; <= 0 where the line is
    clear). A distance below r counts as r (no tangent), which extends it continuously inside the circle."""
    return (np.sqrt(np.maximum(d_p * d_p - r * r, 0.0)) + np.sqrt(np.maximum(d_q * d_q - r * r, 0.0))
            + r * (angle - np.arccos(np.minimum(r / d_p, 1.0)) - np.arccos(np.minimum(r / d_q, 1.0))))


def _single_zone_route(scenario: Scenario) -> Route:
    (cx, cy), r = scenario.zones[0].center, scenario.zones[0].radius
    start, goal = scenario.start, scenario.goal
    best = None
    for side in (1.0, -1.0):  # counter-clockwise, clockwise around the zone
        a_s = tangent_angle(start, (cx, cy), r, side)
        a_g = tangent_angle(goal, (cx, cy), r, -side)
        turn = side * ((side * (a_g - a_s)) % TWO_PI)
        t_s = (cx + r * math.cos(a_s), cy + r * math.sin(a_s))
        t_g = (cx + r * math.cos(a_g), cy + r * math.sin(a_g))
        l_s, l_g = math.dist(start, t_s), math.dist(t_g, goal)
        length = l_s + r * abs(turn) + l_g
        if best is None or length < best.length:
            legs = (Leg(-1, start, start, t_s, l_s), Leg(0, t_s, a_s, turn, r * abs(turn)),
                    Leg(-1, t_g, t_g, goal, l_g))
            best = Route(legs, length, scenario.zones)
    return best


def exact_length_to_neighbourhood(scenario: Scenario) -> float:
    """Exact shortest length to the goal's neighbourhood (the disc of ``goal_radius``): the shortest path to
    the goal cut where it first enters the disc (no path to the disc is shorter when the disc holds no zone:
    a shortest path to the disc is one to its end point, and on to the goal is at most r more)."""
    route, _ = free_route(scenario, to="neighbourhood")
    return math.inf if route is None else route.length


def free_route(scenario: Scenario, to: str = "goal") -> tuple[Route | None, bool]:
    """The free vehicle's shortest route to the goal or to its neighbourhood, and whether it is provably the
    shortest (False only for a neighbourhood that a zone reaches into); (None, True) where none exists."""
    route = shortest_route(scenario)
    if to == "goal" or route is None:
        return route, True
    return cut_route(route, scenario.goal, scenario.goal_radius), neighbourhood_exact(scenario)


def neighbourhood_exact(scenario: Scenario) -> bool:
    """Whether the route to the goal cut at the neighbourhood is the shortest to it: no zone reaches into it."""
    return all(math.dist(scenario.goal, z.center) - z.radius >= scenario.goal_radius for z in scenario.zones)


def exact_lengths_to_neighbourhood(scenario: Scenario, starts: np.ndarray) -> np.ndarray:
    """:func:`exact_length_to_neighbourhood` from many starts: L - r, vectorised, where that is exact (one
    zone whose tangent leg into the goal is at least r long); the per-start function elsewhere."""
    starts = check_starts(starts)
    lengths = exact_lengths(scenario, starts)
    r = scenario.goal_radius
    if closed_form(scenario):
        z = scenario.zones[0]
        last_leg = math.sqrt(max(math.dist(scenario.goal, z.center) ** 2 - z.radius**2, 0.0))
        if last_leg >= r:
            return np.where(np.isnan(lengths), np.nan, np.maximum(lengths - r, 0.0))
    return np.array([np.nan if np.isnan(length) else
                     exact_length_to_neighbourhood(with_start_unchecked(scenario, s, None))
                     for s, length in zip(starts, lengths, strict=False)])
