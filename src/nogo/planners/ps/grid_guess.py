"""PS's initial guess without the exact planner: the shortest path over a coarse grid of the bounds (its edges
judged against the zones, so it serves any zone a segment test can judge), shortened on its own side of every
zone, then pulled taut there (:func:`taut_route`). The global optimum's side of each zone is usually the grid's,
which a local optimiser cannot change."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from nogo.geometry import polyline_length, segments_clear, shortcut_polyline
from nogo.scenario import Scenario
from nogo.shortest.routes import Leg, Route, angle_of, directed_tangent, sample_route, sweep_angle

CELLS = 96
"""Grid points along the longer side of the bounds (at the paper's scale, 12.6 apart: finer than its narrowest
gap between zones, 20)."""
NEIGHBOURS = [(1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)]
"""Each grid point's edges (and their mirror images): 16 directions, so that the grid's shortest path bends
little before it is shortened."""
BAND_POINTS, BAND_SWEEPS = 48, 100
"""The elastic band of :func:`taut_route`: its points and smoothing sweeps (from the shortened grid path, whose
corners lie within a grid step of the taut path, which zones it touches is settled within a hundred)."""


def grid_path(scenario: Scenario, cells: int = CELLS) -> np.ndarray | None:
    """The shortest path from the start to the goal through the grid (its points and edges clear of the
    zones, the start joined to the points it sees nearby), shortened keeping its side of every zone; None where
    the grid finds none. The grid's tree of shortest paths to the goal is made once per layout and goal."""
    start = np.asarray(scenario.start, float)
    tree = _goal_tree(scenario.bounds, tuple((z.center, z.radius) for z in scenario.zones), scenario.goal, cells)
    goal = np.asarray(scenario.goal, float)
    if segments_clear(start, goal, tree.centers, tree.radii)[0]:
        return np.array([start, goal])
    seen = _seen_nearby(start, tree.points, np.isfinite(tree.dist), tree.step, tree.centers, tree.radii)
    if len(seen) == 0:
        return None
    first = seen[np.argmin(np.hypot(*(tree.points[seen] - start).T) + tree.dist[seen])]
    path, v = [first], first
    while v != tree.goal_node:
        v = tree.before[v]
        path.append(v)
    polyline = np.vstack([start, tree.nodes[path]])
    return shortcut_polyline(polyline, tree.centers, tree.radii)


def _seen_nearby(p: np.ndarray, points: np.ndarray, usable: np.ndarray, step: float, centers: np.ndarray,
                 radii: np.ndarray) -> np.ndarray:
    """The usable grid points within 2.5 steps of ``p`` that it sees (the segment to them clear of the zones)."""
    near = np.flatnonzero(usable & (np.hypot(*(points - p).T) <= 2.5 * step))
    return near[segments_clear(np.broadcast_to(p, (len(near), 2)), points[near], centers, radii)]


@dataclass(frozen=True)
class _GoalTree:
    """The grid of one layout and its shortest paths to the goal."""

    points: np.ndarray
    nodes: np.ndarray
    """The grid's points, then the goal."""
    dist: np.ndarray
    """Each grid point's shortest length to the goal through the grid (inf: none)."""
    before: np.ndarray
    """Each node's next node towards the goal."""
    goal_node: int
    step: float
    centers: np.ndarray
    radii: np.ndarray


@lru_cache(maxsize=16)
def _goal_tree(bounds, zones, goal, cells: int) -> _GoalTree:
    from scipy.sparse import coo_matrix  # heavy: only where PS plans without the exact planner
    from scipy.sparse.csgraph import dijkstra

    (x0, x1), (y0, y1) = bounds
    step = max(x1 - x0, y1 - y0) / (cells - 1)
    nx, ny = math.floor((x1 - x0) / step) + 1, math.floor((y1 - y0) / step) + 1
    gx, gy = np.meshgrid(x0 + step * np.arange(nx), y0 + step * np.arange(ny), indexing="ij")
    points = np.column_stack([gx.ravel(), gy.ravel()])
    centers = np.array([c for c, _ in zones], dtype=float).reshape(-1, 2)
    radii = np.array([r for _, r in zones], dtype=float)
    free = (np.hypot(*(points[:, None, :] - centers[None]).transpose(2, 0, 1)) > radii).all(axis=1)
    index = np.arange(nx * ny).reshape(nx, ny)
    a, b = [], []
    for di, dj in NEIGHBOURS:
        i0, i1 = max(0, -di), nx - max(0, di)
        j0, j1 = max(0, -dj), ny - max(0, dj)
        a.append(index[i0:i1, j0:j1].ravel())
        b.append(index[i0 + di:i1 + di, j0 + dj:j1 + dj].ravel())
    a, b = np.concatenate(a), np.concatenate(b)
    keep = free[a] & free[b]
    a, b = a[keep], b[keep]
    clear = segments_clear(points[a], points[b], centers, radii)
    a, b = a[clear], b[clear]
    g = np.asarray(goal, float)
    seen = _seen_nearby(g, points, free, step, centers, radii)
    n = len(points) + 1
    a, b = np.concatenate([a, np.full(len(seen), n - 1)]), np.concatenate([b, seen])
    nodes = np.vstack([points, g])
    weight = np.hypot(*(nodes[a] - nodes[b]).T) + 1e-12
    graph = coo_matrix((np.concatenate([weight, weight]), (np.concatenate([a, b]), np.concatenate([b, a]))),
                       shape=(n, n)).tocsr()
    dist, before = dijkstra(graph, indices=n - 1, return_predecessors=True)
    for arr in (points, nodes, dist, before, centers, radii):
        arr.setflags(write=False)
    return _GoalTree(points, nodes, dist[:-1], before, n - 1, step, centers, radii)


def taut_route(scenario: Scenario, polyline: np.ndarray) -> Route | None:
    """The polyline pulled taut without changing its side of any zone, as a route of straight legs and arcs:
    an elastic band (points along it, each sweep moving every inner point to its neighbours' midpoint and out
    of any zone onto its edge) finds which zones the taut path touches and which way round, and the tangents
    between them (and the ends) make the route. So PS starts from the local optimum of the grid's side of each
    zone with its mesh at the tangent points, as from the exact route. None where the band touches no zone,
    or the route it gives is not clear or not shorter than the polyline (a band that missed a zone)."""
    if len(polyline) < 3 or not scenario.zones:
        return None
    centers = np.array([z.center for z in scenario.zones], dtype=float)
    radii = np.array([z.radius for z in scenario.zones], dtype=float)
    touches = _band_touches(polyline, centers, radii)
    if not touches:
        return None
    ends = [(tuple(map(float, polyline[0])), 0.0, 1.0), *[(scenario.zones[j].center, scenario.zones[j].radius, o)
                                                         for j, o in touches], (tuple(map(float, polyline[-1])),
                                                                                0.0, 1.0)]
    legs, arrive = [], None
    for k in range(len(ends) - 1):
        t = directed_tangent(*ends[k], *ends[k + 1])
        if t is None:
            return None
        leave, nxt, length = t
        if k > 0:  # the arc on the zone from where the last tangent arrived to where this one leaves
            j, o = touches[k - 1]
            a0 = angle_of(arrive, scenario.zones[j].center)
            turn = o * sweep_angle(a0, angle_of(leave, scenario.zones[j].center), o)
            legs.append(Leg(j, arrive, a0, turn, scenario.zones[j].radius * abs(turn)))
        legs.append(Leg(-1, leave, leave, nxt, length))
        arrive = nxt
    route = Route(tuple(legs), sum(leg.length for leg in legs), scenario.zones)
    points, _ = sample_route(route, scenario.speed, 0.05)
    if route.length >= polyline_length(polyline) \
            or not segments_clear(points[:-1], points[1:], centers, radii * (1 - 1e-9)).all():
        return None
    return route


def _band_touches(polyline: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> list[tuple[int, float]]:
    """The zones the elastic band from ``polyline`` settles on, in order, each with its sense of travel (+1
    counter-clockwise)."""
    p = _resampled(polyline, BAND_POINTS)
    near = np.flatnonzero((np.hypot(*(p[:, None, :] - centers[None]).transpose(2, 0, 1)) - radii
                           < 2 * np.hypot(*np.diff(p, axis=0).T).max() + 1e-9).any(axis=0))
    c, r = centers[near], radii[near]
    for sweep in range(BAND_SWEEPS):
        p[1:-1] = 0.5 * (p[:-2] + p[2:])
        d = p[1:-1, None, :] - c[None]
        n = np.hypot(d[..., 0], d[..., 1])
        i, j = np.nonzero(n < r)
        p[1 + i] = c[j] + d[i, j] * (r[j] / n[i, j])[:, None]
        if sweep % 20 == 19 and sweep < BAND_SWEEPS - 20:  # keep the points evenly spread
            p = _resampled(p, BAND_POINTS)
    n = np.hypot(*(p[:, None, :] - c[None]).transpose(2, 0, 1))
    on = np.where((n <= r * (1 + 1e-9)).any(axis=1), np.argmin(n - r, axis=1), -1)
    out: list[tuple[int, float]] = []
    for k in range(1, len(p) - 1):
        if on[k] < 0 or (out and out[-1][0] == near[on[k]]):
            continue
        w, v = p[k] - c[on[k]], p[k + 1] - p[k - 1]
        out.append((int(near[on[k]]), 1.0 if w[0] * v[1] - w[1] * v[0] > 0 else -1.0))
    return out


def _resampled(points: np.ndarray, m: int) -> np.ndarray:
    """``m`` points evenly spread by length along the polyline, its ends kept."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    t = np.linspace(0.0, s[-1], m)
    return np.column_stack([np.interp(t, s, points[:, 0]), np.interp(t, s, points[:, 1])])
