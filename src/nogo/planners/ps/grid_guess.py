"""PS's initial guess without the exact planner: the shortest path over a coarse grid of the bounds (its edges
judged against the zones, so it serves any zone a segment test can judge), shortened on its own side of every
zone. The global optimum's side of each zone is usually the grid's, which a local optimiser cannot change."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from nogo.geometry import segments_clear, shortcut_polyline
from nogo.scenario import Scenario

CELLS = 96
"""Grid points along the longer side of the bounds (at the paper's scale, 12.6 apart: finer than its narrowest
gap between zones, 20)."""
NEIGHBOURS = [(1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2), (2, -1), (1, -2)]
"""Each grid point's edges (and their mirror images): 16 directions, so that the grid's shortest path bends
little before it is shortened."""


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
