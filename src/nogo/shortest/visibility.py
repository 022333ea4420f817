"""Several zones: Dijkstra on the tangent visibility graph (tangent points of start and goal on every circle
and of every bitangent; clear tangent segments and clear arcs between neighbouring points on a circle).
Tangent points and arcs inside another zone are left out, so overlapping zones are handled.

The bounds (a closed box) are an obstacle too, and their outside is left out the same way: the stretches of a
circle beyond them are covered, and a tangent point there is not a node. That is all the box needs. The free
region is the box less the zones; a shortest path bends only where that region is locally non-convex, which
is on the zones' edges: the box's sides are convex from inside, and where a circle crosses a side the region's
corner is narrower than a half-turn. So the path is still tangents and zone arcs, and a straight segment
between two points of the box stays in it."""

from __future__ import annotations

import heapq
import math

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, box_corners, points_free
from nogo.scenario import Scenario
from nogo.shortest.routes import TWO_PI, Leg, Route, on_circle, segment_clear, tangent_angle


def graph_route(scenario: Scenario) -> Route | None:
    zones, bounds = scenario.zones, cutting_bounds(scenario)
    nodes: list[tuple[float, float, int]] = [(*scenario.start, -1), (*scenario.goal, -1)]
    segments: list[tuple[int, int]] = []

    def add(x: float, y: float, zone: int) -> int:
        nodes.append((x, y, zone))
        return len(nodes) - 1

    for i, z in enumerate(zones):
        for end in (0, 1):
            for side in (1.0, -1.0):
                a = tangent_angle(nodes[end][:2], z.center, z.radius, side)
                segments.append((end, add(*on_circle(z, a), i)))
    for i in range(len(zones)):
        for j in range(i + 1, len(zones)):
            for p, q in bitangents(zones[i], zones[j]):
                segments.append((add(*p, i), add(*q, j)))
    free = free_nodes(np.array([n[:2] for n in nodes]), np.array([n[2] for n in nodes]), zones, bounds)
    edges: list[list[tuple[int, float, int, float]]] = [[] for _ in nodes]
    seg = [(a, b) for a, b in segments if free[a] and free[b]]
    if seg:
        p0 = np.array([nodes[a][:2] for a, _ in seg])
        p1 = np.array([nodes[b][:2] for _, b in seg])
        for (a, b), ok in zip(seg, segment_clear(zones, p0, p1), strict=False):
            if ok:
                d = math.dist(nodes[a][:2], nodes[b][:2])
                edges[a].append((b, d, -1, 0.0))
                edges[b].append((a, d, -1, 0.0))
    _add_arcs(nodes, free, zones, bounds, edges)
    return _dijkstra_route(nodes, edges, zones)


def bitangents(z1, z2):
    """The (up to four) common tangent segments of two circles, as pairs of tangent points."""
    (x1, y1), r1, (x2, y2), r2 = z1.center, z1.radius, z2.center, z2.radius
    d = math.hypot(x2 - x1, y2 - y1)
    base = math.atan2(y2 - y1, x2 - x1)
    out = []
    if d > abs(r1 - r2):  # outer tangents: both points on the same normal direction
        beta = math.acos((r1 - r2) / d)
        for s in (1.0, -1.0):
            n = base + s * beta
            out.append((on_circle(z1, n), on_circle(z2, n)))
    if d > r1 + r2:  # inner tangents: opposite normals
        beta = math.acos((r1 + r2) / d)
        for s in (1.0, -1.0):
            n = base + s * beta
            out.append((on_circle(z1, n), on_circle(z2, n + math.pi)))
    return out


def free_nodes(points: np.ndarray, circle: np.ndarray, zones, bounds=None) -> np.ndarray:
    """Whether each node (points (N, 2) on circles (N,), -1 for the start and goal) is clear of every zone
    (with the judge's tolerance) and, a tangent point, inside the closed box ``bounds`` (None: no box; the start
    and goal are the path's ends)."""
    centers = np.array([z.center for z in zones], dtype=float).reshape(-1, 2)
    radii = np.array([z.radius for z in zones], dtype=float) - ZONE_TOLERANCE
    return points_free(points, centers, radii) & (in_box(points, bounds) | (np.asarray(circle) < 0))


def in_box(points, bounds) -> np.ndarray:
    """Whether each point (N, 2) lies in the closed box ``bounds`` ((x_min, x_max), (y_min, y_max)); all
    True for None."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    if bounds is None:
        return np.ones(len(points), dtype=bool)
    lo, hi = box_corners(bounds)
    return ((points >= lo) & (points <= hi)).all(axis=1)


def cutting_bounds(scenario: Scenario):
    """The scenario's bounds where they cut a zone's circle, else None: round circles inside the box, a path
    between two points of it stays in it (tangents and arcs), so the box plays no part and the plane's graph
    is the answer, to the bit."""
    (x0, x1), (y0, y1) = bounds = tuple(tuple(map(float, b)) for b in scenario.bounds)
    inside = all(z.center[0] - z.radius >= x0 and z.center[0] + z.radius <= x1 and z.center[1] - z.radius >= y0
                 and z.center[1] + z.radius <= y1 for z in scenario.zones)
    return None if inside else bounds


def _add_arcs(nodes, free, zones, bounds, edges) -> None:
    """Connect neighbouring nodes on each circle by the arc between them, where no other zone covers it and
    it stays in the box."""
    for i, z in enumerate(zones):
        on = [k for k, n in enumerate(nodes) if n[2] == i and free[k]]
        if len(on) < 2:
            continue
        ang = {k: math.atan2(nodes[k][1] - z.center[1], nodes[k][0] - z.center[0]) % TWO_PI for k in on}
        on.sort(key=ang.get)
        blocked = blocked_intervals(i, zones, bounds)
        for k, a in enumerate(on):
            b = on[(k + 1) % len(on)]
            turn = (ang[b] - ang[a]) % TWO_PI
            if arc_blocked(ang[a], turn, blocked):
                continue
            edges[a].append((b, z.radius * turn, i, turn))
            edges[b].append((a, z.radius * turn, i, -turn))


def blocked_intervals(i: int, zones, bounds=None) -> list[tuple[float, float]]:
    """Angular intervals (start, width) of circle i that lie inside another zone or outside the box
    ``bounds`` (None: no box)."""
    zi = zones[i]
    out = [] if bounds is None else box_intervals(zi, bounds)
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


PLANE = ((-math.inf, math.inf), (-math.inf, math.inf))
"""Bounds that bound nothing (a scenario made with them has the whole plane)."""


def route_in_box(route: Route, bounds) -> bool:
    """Whether every leg of the route keeps to the closed box: a straight leg's ends are in it, an arc meets
    none of its circle's stretches outside it (:func:`box_intervals`)."""
    for leg in route.legs:
        if leg.zone < 0:
            if not in_box(np.array([leg.a, leg.b]), bounds).all():
                return False
            continue
        start, turn = (leg.a, leg.b) if leg.b >= 0 else (leg.a + leg.b, -leg.b)
        if arc_blocked(start % TWO_PI, turn, box_intervals(route.zones[leg.zone], bounds)):
            return False
    return True


def box_intervals(zone, bounds) -> list[tuple[float, float]]:
    """Angular intervals (start, width) of the zone's circle outside the closed box: beyond x_max where
    cos a > (x_max - c_x) / r, and so on for each side."""
    (x0, x1), (y0, y1) = bounds
    (cx, cy), r = zone.center, zone.radius
    out = []
    for toward, room in ((0.0, x1 - cx), (math.pi, cx - x0), (math.pi / 2, y1 - cy), (-math.pi / 2, cy - y0)):
        if room >= r:
            continue
        if room <= -r:
            return [(0.0, TWO_PI)]
        half = math.acos(room / r)
        out.append(((toward - half) % TWO_PI, 2 * half))
    return out


def arc_blocked(start: float, turn: float, blocked) -> bool:
    for b_start, width in blocked:
        s = (start - b_start) % TWO_PI
        if s < width or s + turn > TWO_PI:
            return True
    return False


def dijkstra(edges, source: int, target: int | None = None):
    """Shortest distances from ``source`` over ``edges`` (per node: (to, length, zone, turn)) and, per node,
    the edge it was reached by, (from, zone, turn); stops early once ``target`` is settled."""
    dist = [math.inf] * len(edges)
    prev: list[tuple[int, int, float] | None] = [None] * len(edges)
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, k = heapq.heappop(heap)
        if k == target:
            break
        if d > dist[k]:
            continue
        for b, w, zone, turn in edges[k]:
            if d + w < dist[b]:
                dist[b] = d + w
                prev[b] = (k, zone, turn)
                heapq.heappush(heap, (d + w, b))
    return dist, prev


def _dijkstra_route(nodes, edges, zones) -> Route | None:
    dist, prev = dijkstra(edges, 0, 1)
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
