"""The exact shortest path of the turn-limited vehicle (a Dubins car: given start heading, curvature at most
1 / rho, free final heading) to the goal or to its neighbourhood, around circular zones of radius >= rho.

The derivation: the docs site, `derivations/turn-limited.md`."""

from __future__ import annotations

import math

import numpy as np

from nogo.errors import ScenarioError
from nogo.geometry import ZONE_TOLERANCE
from nogo.scenario import Scenario, Zone, replace_unchecked
from nogo.shortest.goal_graph import goal_graph
from nogo.shortest.routes import (
    TWO_PI,
    Leg,
    Route,
    angle_of,
    chord_clear,
    compact,
    cut_route,
    directed_tangent,
    first_arc_entry,
    sweep_angle,
)
from nogo.shortest.visibility import PLANE, cutting_bounds, in_box, route_in_box


def check_turn_radius(scenario: Scenario) -> float:
    """The scenario's turn radius, refused where a zone is tighter than it."""
    rho = scenario.turning_radius
    for i, z in enumerate(scenario.zones):
        if z.radius < rho:
            raise ScenarioError("turn_radius", f"{rho:g} is larger than zones[{i}].radius = {z.radius:g}: the "
                                               "turn-limited planners need every zone at least as wide as the turn")
    return rho


def turn_limited_route(scenario: Scenario, heading: float, to: str = "goal") -> tuple[Route | None, bool]:
    """The shortest turn-limited route from the scenario's start with ``heading`` (radians), to the goal or to
    its neighbourhood, and whether it is exact (see the module's note); (None, True) where none is clear,
    (None, False) where none that keeps to the bounds was found."""
    box = tuple(tuple(map(float, b)) for b in scenario.bounds)
    # the plane's optimum (the zones' circles inside the box: the graph ignores it), exact where it keeps to the
    # box; a turn can leave the box though every circle is inside it (a goal inside the start's turning circle)
    plane = scenario if cutting_bounds(scenario) is None else replace_unchecked(scenario, bounds=PLANE)
    route, exact = _route(plane, heading, to, lambda route: True)
    if route is None or route_in_box(route, box):
        return route, exact
    if not in_box(np.array([scenario.start]), box)[0]:
        return route, False  # from a start beyond the bounds no path keeps to them (the judge fails it)
    route, _ = _route(scenario, heading, to, lambda route: route_in_box(route, box), box_words=True)
    if route is None and not np.isfinite(goal_graph(scenario).lengths([scenario.start])[0]):
        return None, True  # not even the free vehicle reaches the goal in the box
    return route, False


def _route(scenario: Scenario, heading: float, to: str, keep, box_words: bool = False) -> tuple[Route | None, bool]:
    """:func:`turn_limited_route` among the candidates ``keep`` passes, on the scenario's graph; ``box_words``:
    with :func:`_csc_to_goal`'s too (never shorter than the plane's optimum, but in a box they may be the
    shortest that keep to it)."""
    rho = check_turn_radius(scenario)
    start, goal = scenario.start, scenario.goal
    zones = scenario.zones
    n = len(zones)
    pieces: list[Route] = []
    graph = goal_graph(scenario)
    dist, toward = graph.directed
    for o1 in (1.0, -1.0):
        c1 = _turning_centre(start, heading, rho, o1)
        circle = Zone(c1, rho)
        a0 = angle_of(start, c1)
        # CS to the goal
        t = directed_tangent(c1, rho, o1, goal, 0.0, 0.0)
        if t is not None:
            p1, _, length = t
            sweep = sweep_angle(a0, angle_of(p1, c1), o1)
            if _arc_clear(c1, rho, a0, o1 * sweep, zones) and _segment_clear(p1, goal, zones):
                pieces.append(Route((Leg(n, start, a0, o1 * sweep, rho * sweep), Leg(-1, p1, p1, goal, length)),
                                    rho * sweep + length, (*zones, circle)))
        # CS onto a zone, then the graph
        for i, z in enumerate(zones):
            for o2 in (1.0, -1.0):
                t = directed_tangent(c1, rho, o1, z.center, z.radius, o2)
                if t is None:
                    continue
                p1, p2, length = t
                sweep = sweep_angle(a0, angle_of(p1, c1), o1)
                if not (_arc_clear(c1, rho, a0, o1 * sweep, zones) and _segment_clear(p1, p2, zones)
                        and _point_free(p2, zones, i)):
                    continue
                theta = angle_of(p2, z.center) % TWO_PI
                nodes, arcs = graph.first_nodes(i, theta, o2)
                node, arc = int(nodes), float(arcs)
                if node < 0:
                    continue
                rest = dist[node, 0 if o2 > 0 else 1]
                if not math.isfinite(rest):
                    continue
                legs = [Leg(n, start, a0, o1 * sweep, rho * sweep), Leg(-1, p1, p1, p2, length),
                        Leg(i, p2, theta, o2 * arc, z.radius * arc)]
                legs += _graph_legs(graph, toward, 2 * node + (0 if o2 > 0 else 1))
                pieces.append(Route(tuple(legs), rho * sweep + length + z.radius * arc + rest, (*zones, circle)))
        # CC through the goal
        for c2 in _circle_intersections(c1, 2 * rho, goal, rho):
            q = ((c1[0] + c2[0]) / 2, (c1[1] + c2[1]) / 2)
            s1 = sweep_angle(a0, angle_of(q, c1), o1)
            a2 = angle_of(q, c2)
            s2 = sweep_angle(a2, angle_of(goal, c2), -o1)
            if _arc_clear(c1, rho, a0, o1 * s1, zones) and _arc_clear(c2, rho, a2, -o1 * s2, zones):
                pieces.append(Route((Leg(n, start, a0, o1 * s1, rho * s1), Leg(n + 1, q, a2, -o1 * s2, rho * s2)),
                                    rho * (s1 + s2), (*zones, circle, Zone(c2, rho))))
        if box_words:
            pieces += _csc_to_goal(start, goal, heading, rho, o1, c1, a0, zones)
    if to == "goal":
        pieces = [p for p in pieces if keep(p)]
        if not pieces:
            return None, True
        return compact(min(pieces, key=lambda p: p.length)), True
    return _to_neighbourhood(scenario, rho, heading, pieces, keep)


def _to_neighbourhood(scenario: Scenario, rho: float, heading: float,
                      pieces: list[Route], keep) -> tuple[Route | None, bool]:
    goal, r, zones, start = scenario.goal, scenario.goal_radius, scenario.zones, scenario.start
    exact = all(math.dist(goal, z.center) - z.radius >= r for z in scenario.zones)
    n = len(zones)
    candidates = []
    for p in pieces:
        cut = cut_route(p, goal, r)
        if cut is not None:
            candidates.append(cut)
    for o1 in (1.0, -1.0):
        c1 = _turning_centre(start, heading, rho, o1)
        a0 = angle_of(start, c1)
        whole = Route((Leg(n, start, a0, o1 * TWO_PI, TWO_PI * rho),), TWO_PI * rho, (*zones, Zone(c1, rho)))
        cut = cut_route(whole, goal, r)
        if cut is not None and _arc_clear(c1, rho, a0, cut.legs[0].b, zones):
            candidates.append(cut)
        if min(math.dist(_turning_centre(start, heading, rho, o), goal) for o in (1.0, -1.0)) >= rho + r:
            continue  # a shortest path to the disc is one to its end point, CC only inside a turning circle
        cc = _cc_into_disc(scenario, rho, o1, c1, a0)
        if cc is not None:
            candidates.append(cc)
    candidates = [c for c in candidates if keep(c)]
    if not candidates:
        return None, exact
    return compact(min(candidates, key=lambda p: p.length)), exact


CSC_FINAL_CIRCLES = 72
"""Final turning circles through the goal :func:`_csc_to_goal` tries, evenly round it."""


def _csc_to_goal(start, goal, heading: float, rho: float, o1: float, c1, a0: float, zones) -> list[Route]:
    """Turn, straight, turn onto the goal, the last turn on each of :data:`CSC_FINAL_CIRCLES` circles through
    the goal, both ways: the paths that leave a goal inside the start's turning circle without the loop a CC
    path takes (which a box may cut). Clear of the zones; whether they keep to the box is the caller's test."""
    n, out = len(zones), []
    for k in range(CSC_FINAL_CIRCLES):
        phi = TWO_PI * k / CSC_FINAL_CIRCLES
        c3 = (goal[0] + rho * math.cos(phi), goal[1] + rho * math.sin(phi))
        for o3 in (1.0, -1.0):
            t = directed_tangent(c1, rho, o1, c3, rho, o3)
            if t is None:
                continue
            p1, p2, length = t
            s1 = sweep_angle(a0, angle_of(p1, c1), o1)
            a2 = angle_of(p2, c3)
            s3 = sweep_angle(a2, angle_of(goal, c3), o3)
            if _arc_clear(c1, rho, a0, o1 * s1, zones) and _segment_clear(p1, p2, zones) \
                    and _arc_clear(c3, rho, a2, o3 * s3, zones):
                out.append(Route((Leg(n, start, a0, o1 * s1, rho * s1), Leg(-1, p1, p1, p2, length),
                                  Leg(n + 1, p2, a2, o3 * s3, rho * s3)), rho * (s1 + s3) + length,
                                 (*zones, Zone(c1, rho), Zone(c3, rho))))
    return out


def _turning_centre(p, heading: float, rho: float, o: float) -> tuple[float, float]:
    """Centre of the turning circle at p: to the left (o = +1) or right (o = -1) of the heading."""
    return (p[0] - o * rho * math.sin(heading), p[1] + o * rho * math.cos(heading))


def _cc_into_disc(scenario: Scenario, rho: float, o1: float, c1, a0) -> Route | None:
    """Arc on the first circle for s1, then the opposite circle until it enters the disc; s1 minimised over a
    sampled range, refined by golden section around the best sample."""
    goal, r, zones, n = scenario.goal, scenario.goal_radius, scenario.zones, len(scenario.zones)

    def build(s1: float) -> Route | None:
        q = (c1[0] + rho * math.cos(a0 + o1 * s1), c1[1] + rho * math.sin(a0 + o1 * s1))
        c2 = (2 * q[0] - c1[0], 2 * q[1] - c1[1])
        a2 = angle_of(q, c2)
        if math.dist(q, goal) <= r:
            return None  # entered on the first arc: the single-arc family has it
        s2 = first_arc_entry(c2, rho, a2, -o1, goal, r)
        if s2 is None or not (_arc_clear(c1, rho, a0, o1 * s1, zones) and _arc_clear(c2, rho, a2, -o1 * s2, zones)):
            return None
        return Route((Leg(n, scenario.start, a0, o1 * s1, rho * s1), Leg(n + 1, q, a2, -o1 * s2, rho * s2)),
                     rho * (s1 + s2), (*zones, Zone(c1, rho), Zone(c2, rho)))

    def length(s1: float) -> float:
        p = build(s1)
        return math.inf if p is None else p.length

    grid = np.linspace(0.0, TWO_PI, 181)
    values = [length(s) for s in grid]
    k = int(np.argmin(values))
    if not math.isfinite(values[k]):
        return None
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    g = (math.sqrt(5) - 1) / 2
    for _ in range(60):
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        if length(m1) <= length(m2):
            hi = m2
        else:
            lo = m1
    best = min((build(s) for s in (lo, hi, grid[k])), key=lambda p: math.inf if p is None else p.length)
    return best


def _graph_legs(graph, toward, state: int) -> list[Leg]:
    legs = []
    while state != 0:
        nxt, zone, turn = toward[state]
        a, b = graph.nodes[state // 2][:2], graph.nodes[nxt // 2][:2]
        if zone < 0:
            legs.append(Leg(-1, a, a, b, math.dist(a, b)))
        else:
            z = graph.zones[zone]
            legs.append(Leg(zone, a, angle_of(a, z.center), turn, z.radius * abs(turn)))
        state = nxt
    return legs


def _circle_intersections(c1, r1: float, c2, r2: float):
    d = math.dist(c1, c2)
    if d == 0 or d > r1 + r2 or d < abs(r1 - r2):
        return []
    a = (d * d + r1 * r1 - r2 * r2) / (2 * d)
    h = math.sqrt(max(r1 * r1 - a * a, 0.0))
    ux, uy = (c2[0] - c1[0]) / d, (c2[1] - c1[1]) / d
    mx, my = c1[0] + a * ux, c1[1] + a * uy
    return [(mx - h * uy, my + h * ux), (mx + h * uy, my - h * ux)]




def _arc_clear(c, rho: float, a0: float, turn: float, zones) -> bool:
    """No point of the arc (centre c, from angle a0 turning ``turn``) inside a zone, less the tolerance."""
    sense = 1.0 if turn >= 0 else -1.0
    for z in zones:
        limit = z.radius - ZONE_TOLERANCE
        d = math.dist(c, z.center)
        if d - rho >= limit or (d == 0 and rho >= limit):
            continue  # the whole circle keeps out
        ends = [(c[0] + rho * math.cos(a0), c[1] + rho * math.sin(a0)),
                (c[0] + rho * math.cos(a0 + turn), c[1] + rho * math.sin(a0 + turn))]
        if any(math.dist(p, z.center) < limit for p in ends):
            return False
        if d > 0 and sweep_angle(a0, angle_of(z.center, c), sense) <= abs(turn) and abs(d - rho) < limit:
            return False  # the circle's nearest point to the zone lies on the arc and inside it
    return True


def _segment_clear(p, q, zones) -> bool:
    return all(chord_clear(p, q, z.center, z.radius - ZONE_TOLERANCE) for z in zones)


def _point_free(p, zones, own: int) -> bool:
    return all(j == own or math.dist(p, z.center) >= z.radius - ZONE_TOLERANCE for j, z in enumerate(zones))
