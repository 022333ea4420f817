"""The exact planner: the true shortest path around circular zones for a vehicle with free heading.

One zone: the straight line when it is clear, else tangent - arc - tangent on the shorter side (length
sqrt(d_S^2 - r^2) + sqrt(d_G^2 - r^2) + r (theta - acos(r/d_S) - acos(r/d_G))). Several zones: Dijkstra on the
tangent visibility graph, whose nodes are the tangent points of start and goal on every circle and of every
bitangent, and whose edges are the clear tangent segments and the clear arcs between neighbouring nodes on a
circle. Tangent points and arcs inside another zone are left out, so overlapping zones are handled; a start or
goal walled in gives ``reason="unreachable"``.

Bounds are not obstacles here: a shortest path that leaves the bounds is judged ``out_of_bounds``.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, first_disc_entry
from nogo.plan import Plan, failed_plan, judge_path, path_plan
from nogo.scenario import Scenario

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class ExactConfig:
    """Options of the exact planner."""

    arc_step: float = math.radians(2.0)
    """Largest angle between the samples of an arc, radians. Arcs are drawn as the circumscribed polygon,
    whose edges are tangent to the circle, so no segment of the polyline cuts the zone."""


class ExactPlanner:
    """Shortest path around the zones; ``plan(scenario)`` returns a :class:`~nogo.plan.Plan`."""

    method = "exact"

    def __init__(self, config: ExactConfig | None = None):
        self.config = config or ExactConfig()

    def plan(self, scenario: Scenario) -> Plan:
        """The shortest path from ``scenario.start`` to ``scenario.goal``."""
        t0 = time.perf_counter()
        route = shortest_route(scenario)
        if route is None:
            return failed_plan(self.method, scenario, "unreachable", time.perf_counter() - t0)
        points, times = sample_route(route, scenario.speed, self.config.arc_step)
        # With one zone the polygon's edges are tangent to it and cannot enter it; with several, a corner may
        # graze a neighbouring zone: sample finer and retry.
        for _ in range(2 if len(scenario.zones) > 1 else 0):
            if judge_path(scenario, points, stop_at_goal=False).success:
                break
            points, times = sample_route(route, scenario.speed, self.config.arc_step / 16)
        return path_plan(self.method, points, times, time.perf_counter() - t0, length=route.length,
                         n_arcs=sum(1 for leg in route.legs if leg.zone >= 0))


# ----------------------------------------------------------------------------------------------------------
# Routes: a sequence of straight legs and arcs


@dataclass(frozen=True)
class Leg:
    """A straight leg (``zone = -1``) from ``a`` to ``b``, or an arc on ``zone`` from angle ``a`` turning ``b``
    radians (positive counter-clockwise)."""

    zone: int
    start: tuple[float, float]
    a: float | tuple[float, float]
    b: float | tuple[float, float]
    length: float


@dataclass(frozen=True)
class Route:
    """An exact shortest path: its legs, its exact length and the scenario's zones."""

    legs: tuple[Leg, ...]
    length: float
    zones: tuple


def shortest_route(scenario: Scenario) -> Route | None:
    """The exact shortest route, or None when the goal cannot be reached."""
    start, goal = scenario.start, scenario.goal
    if all(_chord_clear(start, goal, z.center, z.radius - ZONE_TOLERANCE) for z in scenario.zones):
        d = math.dist(start, goal)
        return Route((Leg(-1, start, start, goal, d),), d, scenario.zones)
    if len(scenario.zones) == 1:
        return _single_zone_route(scenario)
    return _graph_route(scenario)


def exact_length(scenario: Scenario) -> float:
    """Exact shortest length from start to goal (inf when unreachable)."""
    route = shortest_route(scenario)
    return math.inf if route is None else route.length


def exact_lengths(scenario: Scenario, starts: np.ndarray) -> np.ndarray:
    """Exact shortest lengths to the goal from many starts at once, shape (N,); nan for a start inside a zone,
    inf where unreachable. One zone: closed form, vectorised; several: the graph per start."""
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    centers = np.array([z.center for z in scenario.zones])
    radii = np.array([z.radius for z in scenario.zones])
    inside = (np.linalg.norm(starts[:, None, :] - centers[None], axis=-1) <= radii[None]).any(axis=1)
    if len(scenario.zones) == 1:
        lengths = _single_zone_lengths(starts, np.asarray(scenario.goal, float), centers[0], radii[0])
    else:
        lengths = np.array([np.nan if bad else _graph_length(scenario, s) for s, bad in zip(starts, inside)])
    return np.where(inside, np.nan, lengths)


def _graph_length(scenario: Scenario, start: np.ndarray) -> float:
    route = shortest_route(_with_start_unchecked(scenario, start))
    return math.inf if route is None else route.length


def _with_start_unchecked(scenario: Scenario, start) -> Scenario:
    s = object.__new__(Scenario)
    for name in scenario.__dataclass_fields__:
        object.__setattr__(s, name, getattr(scenario, name))
    object.__setattr__(s, "start", (float(start[0]), float(start[1])))
    return s


def _single_zone_lengths(starts: np.ndarray, goal: np.ndarray, center: np.ndarray, r: float) -> np.ndarray:
    """Tangent - arc - tangent length where the straight line is blocked, else the straight distance."""
    blocked = np.isfinite(first_disc_entry(starts, np.broadcast_to(goal, starts.shape), center,
                                           r - ZONE_TOLERANCE)[:, 0])
    u, v = starts - center, goal - center
    d_s, d_g = np.linalg.norm(u, axis=1), float(np.linalg.norm(v))
    theta = np.arctan2(np.abs(u[:, 0] * v[1] - u[:, 1] * v[0]), u @ v)
    with np.errstate(invalid="ignore", divide="ignore"):
        around = (np.sqrt(d_s**2 - r * r) + math.sqrt(d_g**2 - r * r)
                  + r * (theta - np.arccos(np.minimum(r / d_s, 1.0)) - math.acos(min(r / d_g, 1.0))))
    return np.where(blocked, around, np.linalg.norm(starts - goal, axis=1))


def _single_zone_route(scenario: Scenario) -> Route:
    (cx, cy), r = scenario.zones[0].center, scenario.zones[0].radius
    start, goal = scenario.start, scenario.goal
    best = None
    for side in (1.0, -1.0):  # counter-clockwise, clockwise around the zone
        a_s = _tangent_angle(start, (cx, cy), r, side)
        a_g = _tangent_angle(goal, (cx, cy), r, -side)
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


def _tangent_angle(p, c, r: float, side: float) -> float:
    """Angle (from the centre) of the tangent point of ``p`` on the circle; side +1 / -1 picks which."""
    base = math.atan2(p[1] - c[1], p[0] - c[0])
    return base + side * math.acos(r / math.dist(p, c))


def _chord_clear(p, q, c, r: float) -> bool:
    """Scalar form of the open-disc test of :func:`nogo.geometry.first_disc_entry` for one segment."""
    dx, dy, wx, wy = q[0] - p[0], q[1] - p[1], p[0] - c[0], p[1] - c[1]
    a, b, cc = dx * dx + dy * dy, dx * wx + dy * wy, wx * wx + wy * wy - r * r
    if cc < 0:
        return False
    disc = b * b - a * cc
    if a == 0 or disc <= 0:
        return True
    t = (-b - math.sqrt(disc)) / a
    return not (0 <= t < 1)


def _segment_clear(zones, p0, p1) -> np.ndarray:
    centers = np.array([z.center for z in zones])
    radii = np.array([z.radius for z in zones]) - ZONE_TOLERANCE
    return ~np.isfinite(first_disc_entry(p0, p1, centers, radii)).any(axis=1)


# ----------------------------------------------------------------------------------------------------------
# Several zones: the tangent visibility graph


def _graph_route(scenario: Scenario) -> Route | None:
    zones = scenario.zones
    nodes: list[tuple[float, float, int]] = [(*scenario.start, -1), (*scenario.goal, -1)]
    segments: list[tuple[int, int]] = []

    def add(x: float, y: float, zone: int) -> int:
        nodes.append((x, y, zone))
        return len(nodes) - 1

    for i, z in enumerate(zones):
        for end in (0, 1):
            for side in (1.0, -1.0):
                a = _tangent_angle(nodes[end][:2], z.center, z.radius, side)
                segments.append((end, add(*_on_circle(z, a), i)))
    for i in range(len(zones)):
        for j in range(i + 1, len(zones)):
            for p, q in _bitangents(zones[i], zones[j]):
                segments.append((add(*p, i), add(*q, j)))
    free = _free_nodes(nodes, zones)
    edges: list[list[tuple[int, float, int, float]]] = [[] for _ in nodes]
    seg = [(a, b) for a, b in segments if free[a] and free[b]]
    if seg:
        p0 = np.array([nodes[a][:2] for a, _ in seg])
        p1 = np.array([nodes[b][:2] for _, b in seg])
        for (a, b), ok in zip(seg, _segment_clear(zones, p0, p1)):
            if ok:
                d = math.dist(nodes[a][:2], nodes[b][:2])
                edges[a].append((b, d, -1, 0.0))
                edges[b].append((a, d, -1, 0.0))
    _add_arcs(nodes, free, zones, edges)
    return _dijkstra_route(nodes, edges, zones)


def _on_circle(z, angle: float) -> tuple[float, float]:
    return (z.center[0] + z.radius * math.cos(angle), z.center[1] + z.radius * math.sin(angle))


def _bitangents(z1, z2):
    """The (up to four) common tangent segments of two circles, as pairs of tangent points."""
    (x1, y1), r1, (x2, y2), r2 = z1.center, z1.radius, z2.center, z2.radius
    d = math.hypot(x2 - x1, y2 - y1)
    base = math.atan2(y2 - y1, x2 - x1)
    out = []
    if d > abs(r1 - r2):  # outer tangents: both points on the same normal direction
        beta = math.acos((r1 - r2) / d)
        for s in (1.0, -1.0):
            n = base + s * beta
            out.append((_on_circle(z1, n), _on_circle(z2, n)))
    if d > r1 + r2:  # inner tangents: opposite normals
        beta = math.acos((r1 + r2) / d)
        for s in (1.0, -1.0):
            n = base + s * beta
            out.append((_on_circle(z1, n), _on_circle(z2, n + math.pi)))
    return out


def _free_nodes(nodes, zones) -> list[bool]:
    pts = np.array([n[:2] for n in nodes])
    centers = np.array([z.center for z in zones])
    radii = np.array([z.radius for z in zones]) - ZONE_TOLERANCE
    return list(~(np.linalg.norm(pts[:, None] - centers[None], axis=-1) < radii[None]).any(axis=1))


def _add_arcs(nodes, free, zones, edges) -> None:
    """Connect neighbouring nodes on each circle by the arc between them, where no other zone covers it."""
    for i, z in enumerate(zones):
        on = [k for k, n in enumerate(nodes) if n[2] == i and free[k]]
        if len(on) < 2:
            continue
        ang = {k: math.atan2(nodes[k][1] - z.center[1], nodes[k][0] - z.center[0]) % TWO_PI for k in on}
        on.sort(key=ang.get)
        blocked = _blocked_intervals(i, zones)
        for k, a in enumerate(on):
            b = on[(k + 1) % len(on)]
            turn = (ang[b] - ang[a]) % TWO_PI
            if _arc_blocked(ang[a], turn, blocked):
                continue
            edges[a].append((b, z.radius * turn, i, turn))
            edges[b].append((a, z.radius * turn, i, -turn))


def _blocked_intervals(i: int, zones) -> list[tuple[float, float]]:
    """Angular intervals (start, width) of circle i that lie inside another zone."""
    zi, out = zones[i], []
    for j, zj in enumerate(zones):
        if j == i:
            continue
        d = math.dist(zi.center, zj.center)
        if d >= zi.radius + zj.radius or d + zj.radius <= zi.radius:
            continue
        if d + zi.radius <= zj.radius:
            return [(0.0, TWO_PI)]
        half = math.acos((d * d + zi.radius**2 - zj.radius**2) / (2 * d * zi.radius))
        toward = math.atan2(zj.center[1] - zi.center[1], zj.center[0] - zi.center[0])
        out.append(((toward - half) % TWO_PI, 2 * half))
    return out


def _arc_blocked(start: float, turn: float, blocked) -> bool:
    for b_start, width in blocked:
        s = (start - b_start) % TWO_PI
        if s < width or s + turn > TWO_PI:
            return True
    return False


def _dijkstra_route(nodes, edges, zones) -> Route | None:
    dist = [math.inf] * len(nodes)
    prev: list[tuple[int, int, float] | None] = [None] * len(nodes)
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, k = heapq.heappop(heap)
        if k == 1:
            break
        if d > dist[k]:
            continue
        for b, w, zone, turn in edges[k]:
            if d + w < dist[b]:
                dist[b] = d + w
                prev[b] = (k, zone, turn)
                heapq.heappush(heap, (d + w, b))
    if not math.isfinite(dist[1]):
        return None
    legs, k = [], 1
    while prev[k] is not None:
        a, zone, turn = prev[k]
        pa, pb = nodes[a][:2], nodes[k][:2]
        if zone < 0:
            legs.append(Leg(-1, pa, pa, pb, math.dist(pa, pb)))
        else:
            z = zones[zone]
            angle = math.atan2(pa[1] - z.center[1], pa[0] - z.center[0])
            legs.append(Leg(zone, pa, angle, turn, z.radius * abs(turn)))
        k = a
    return Route(tuple(reversed(legs)), dist[1], zones)


# ----------------------------------------------------------------------------------------------------------
# Sampling a route into a polyline


def sample_route(route: Route, speed: float, arc_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points and times along a route; each arc becomes its circumscribed polygon (edges tangent to the
    circle, corners at the angles (k - 1/2) * step), each point timed where the true path passes it."""
    pts, times, s = [np.array([route.legs[0].start])], [np.zeros(1)], 0.0
    for leg in route.legs:
        if leg.zone >= 0:
            z = route.zones[leg.zone]
            m = max(1, math.ceil(abs(leg.b) / arc_step))
            step = leg.b / m
            k = np.arange(m) + 0.5
            a = leg.a + k * step
            reach = z.radius / math.cos(step / 2)
            pts.append(np.column_stack([z.center[0] + reach * np.cos(a), z.center[1] + reach * np.sin(a)]))
            times.append((s + z.radius * abs(step) * k) / speed)
            end = _on_circle(z, leg.a + leg.b)
        else:
            end = leg.b
        s += leg.length
        pts.append(np.array([end]))
        times.append(np.array([s / speed]))
    return np.concatenate(pts), np.concatenate(times)


def route_states(route: Route, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, unit tangent and curvature vector (towards the centre on arcs, 0 on straight legs) at the
    arc lengths ``s`` along a route, each of shape (len(s), 2)."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, route.length)
    pos, tan, curv = np.zeros((len(s), 2)), np.zeros((len(s), 2)), np.zeros((len(s), 2))
    ends = np.cumsum([leg.length for leg in route.legs])
    leg_of = np.minimum(np.searchsorted(ends, s, side="left"), len(route.legs) - 1)
    begins = ends - [leg.length for leg in route.legs]
    for k, leg in enumerate(route.legs):
        sel = leg_of == k
        ds = s[sel] - begins[k]
        if leg.zone < 0:
            a, b = np.asarray(leg.a), np.asarray(leg.b)
            u = (b - a) / leg.length if leg.length > 0 else np.zeros(2)
            pos[sel] = a + ds[:, None] * u
            tan[sel] = u
            continue
        z = route.zones[leg.zone]
        sign = 1.0 if leg.b >= 0 else -1.0
        ang = leg.a + sign * ds / z.radius
        radial = np.column_stack([np.cos(ang), np.sin(ang)])
        pos[sel] = np.asarray(z.center) + z.radius * radial
        tan[sel] = sign * np.column_stack([-np.sin(ang), np.cos(ang)])
        curv[sel] = -radial / z.radius
    return pos, tan, curv


def exact_length_to_neighbourhood(scenario: Scenario) -> float:
    """Exact shortest length to the goal's neighbourhood (the disc of ``goal_radius``): the shortest path to
    the goal cut where it first enters the disc (L - r for a final straight leg at least r long; no path
    to the disc is shorter when the disc holds no zone, by the triangle inequality)."""
    route = shortest_route(scenario)
    if route is None:
        return math.inf
    r = scenario.goal_radius
    if math.dist(scenario.start, scenario.goal) <= r:
        return 0.0
    last = route.legs[-1]
    if last.zone < 0 and last.length >= r:
        return route.length - r
    s = np.linspace(0.0, route.length, 4001)
    pos, _, _ = route_states(route, s)
    inside = np.linalg.norm(pos - np.asarray(scenario.goal), axis=1) <= r
    lo, hi = s[max(int(np.argmax(inside)) - 1, 0)], s[int(np.argmax(inside))]
    for _ in range(60):
        mid = (lo + hi) / 2
        p, _, _ = route_states(route, np.array([mid]))
        lo, hi = (lo, mid) if math.dist(p[0], scenario.goal) <= r else (mid, hi)
    return hi


def exact_lengths_to_neighbourhood(scenario: Scenario, starts: np.ndarray) -> np.ndarray:
    """:func:`exact_length_to_neighbourhood` from many starts: L - r, vectorised, where that is exact (one
    zone whose tangent leg into the goal is at least r long); the per-start function elsewhere."""
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    lengths = exact_lengths(scenario, starts)
    r = scenario.goal_radius
    if len(scenario.zones) == 1:
        z = scenario.zones[0]
        last_leg = math.sqrt(max(math.dist(scenario.goal, z.center) ** 2 - z.radius**2, 0.0))
        if last_leg >= r:
            return np.where(np.isnan(lengths), np.nan, np.maximum(lengths - r, 0.0))
    return np.array([np.nan if np.isnan(length) else
                     exact_length_to_neighbourhood(_with_start_unchecked(scenario, s))
                     for s, length in zip(starts, lengths)])
