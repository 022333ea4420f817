"""Exact shortest paths to the goal from many starts among several zones, with the graph built once.

The tangent visibility graph without the start (the goal's tangent points on every circle, every bitangent,
the clear arcs between neighbouring points of a circle) does not depend on the start: it is solved once,
backwards from the goal, for the distance D(N) of every node N. A start p then joins it by itself: straight to
the goal where that is clear, or along a clear tangent to a circle, touching it at T on side s, round the
circle in the direction s to the first node N met (an arc that meets a covered stretch of the circle first is
no way: one inside another zone or outside the bounds, see :mod:`nogo.shortest.visibility`), and on from N:
|p - T| + r * arc(T, N) + D(N), the least over circles and sides. A shortest path
never turns back along a circle, so this is the graph's answer with the start in it
(:func:`nogo.shortest.visibility.graph_route`, which the tests hold it to), vectorised over the starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, first_disc_entry, points_free, segments_clear
from nogo.scenario import Scenario
from nogo.shortest.routes import TWO_PI, Leg, Route
from nogo.shortest.visibility import (
    arc_blocked,
    blocked_intervals,
    cutting_bounds,
    dijkstra,
    free_nodes,
    in_box,
)


@dataclass(frozen=True)
class _Join:
    """How each start joins the graph: the target of its first leg, and the rest of the way."""

    length: np.ndarray      # (N,) exact shortest length, inf where unreachable
    straight: np.ndarray    # (N,) True: straight to the goal
    zone: np.ndarray        # (N,) circle first touched (-1: straight or none)
    side: np.ndarray        # (N,) +1 counter-clockwise, -1 clockwise
    tangent: np.ndarray     # (N, 2) where it touches the circle
    turn: np.ndarray        # (N,) signed arc to the first node
    node: np.ndarray        # (N,) that node (-1: none)


JOIN_CHUNK = 1 << 18
"""(start, circle, side) candidates :meth:`GoalGraph.join` tests at a time."""


class GoalGraph:
    """The start-free visibility graph of a goal and its zones, solved backwards from the goal."""

    def __init__(self, goal, zones, bounds=None):
        self.goal, self.zones = (float(goal[0]), float(goal[1])), tuple(zones)
        self.bounds = bounds
        """The closed box the paths keep to, ((x_min, x_max), (y_min, y_max)); None: the whole plane."""
        points, zone, seg = _candidates(self.goal, self.zones)
        centers = np.array([z.center for z in self.zones], dtype=float).reshape(-1, 2)
        radii = np.array([z.radius for z in self.zones], dtype=float)
        free = free_nodes(points, zone, self.zones, bounds)
        seg = seg[free[seg[:, 0]] & free[seg[:, 1]]]
        seg = seg[segments_clear(points[seg[:, 0]], points[seg[:, 1]], centers, radii - ZONE_TOLERANCE)]
        # a node no clear tangent touches only passes arcs on: dropped, its neighbours' arc joins across it
        live = np.zeros(len(points), dtype=bool)
        live[0], live[seg.ravel()] = True, True
        number = np.cumsum(live) - 1
        points, zone, seg = points[live], zone[live], number[seg]
        nodes = list(zip(points[:, 0].tolist(), points[:, 1].tolist(), zone.tolist(), strict=True))
        edges: list[list[tuple[int, float, int, float]]] = [[] for _ in nodes]
        lengths = np.hypot(*(points[seg[:, 1]] - points[seg[:, 0]]).T).tolist()
        for (a, b), d in zip(seg.tolist(), lengths, strict=True):
            edges[a].append((b, d, -1, 0.0))
            edges[b].append((a, d, -1, 0.0))
        on_zone: list[list[int]] = [[] for _ in self.zones]
        for k, i in enumerate(zone.tolist()):
            if i >= 0:
                on_zone[i].append(k)
        self._circles = [self._circle(i, nodes, on_zone[i], edges) for i in range(len(self.zones))]
        self.nodes, self.edges = nodes, edges
        self.dist, self.toward = _solve(edges)

    def _circle(self, i: int, nodes, on: list[int], edges):
        """Circle i: its free nodes (``on``) and the ends of its covered stretches (walls, node -1), by angle;
        and the arcs between neighbouring nodes, added to ``edges``."""
        z = self.zones[i]
        ang = {k: math.atan2(nodes[k][1] - z.center[1], nodes[k][0] - z.center[0]) % TWO_PI for k in on}
        on.sort(key=ang.get)
        blocked = blocked_intervals(i, self.zones, self.bounds)
        for k, a in enumerate(on if len(on) > 1 else []):
            b = on[(k + 1) % len(on)]
            turn = (ang[b] - ang[a]) % TWO_PI
            if not arc_blocked(ang[a], turn, blocked):
                edges[a].append((b, z.radius * turn, i, turn))
                edges[b].append((a, z.radius * turn, i, -turn))
        marks = [(ang[k], k) for k in on]
        for start, width in blocked:
            marks += [(start % TWO_PI, -1), ((start + width) % TWO_PI, -1)]
        marks.sort()
        return np.array([m[0] for m in marks]), np.array([m[1] for m in marks], dtype=int)

    def first_nodes(self, i: int, angles, side: float) -> tuple[np.ndarray, np.ndarray]:
        """Going round circle i from the given angles in direction ``side`` (+1 counter-clockwise): the first
        mark met, a node (-1 where it is a covered stretch, or where the circle has no node), and the arc to it."""
        marks, kinds = self._circles[i]
        theta = np.mod(np.asarray(angles, dtype=float), TWO_PI)
        if not len(marks):
            return np.full(theta.shape, -1), np.zeros(theta.shape)
        if side > 0:
            k = np.searchsorted(marks, theta, side="right") % len(marks)
            arc = np.mod(marks[k] - theta, TWO_PI)
        else:
            k = (np.searchsorted(marks, theta, side="left") - 1) % len(marks)
            arc = np.mod(theta - marks[k], TWO_PI)
        return kinds[k], arc

    @cached_property
    def directed(self) -> tuple[np.ndarray, list]:
        """Distances to the goal of each node *moving on in a given direction round its circle*, shape
        (n_nodes, 2) (column 0 counter-clockwise, 1 clockwise), and the next state of each, (node, column,
        zone, turn) or None: the graph of a vehicle that cannot turn back. A tangent segment from a to b leaves a
        in the direction sign((a - c_a) x (b - a)) and arrives at b in sign((b - c_b) x (b - a)); an arc keeps
        its direction. Used by the turn-limited planner, which arrives on a circle in a given direction."""
        n = len(self.nodes)
        rev: list[list[tuple[int, float, int, float]]] = [[] for _ in range(2 * n)]

        def state(k: int, sense: float) -> int:
            return 0 if k == 0 else 2 * k + (0 if sense > 0 else 1)

        def sense(k: int, direction) -> float:
            c = self.zones[self.nodes[k][2]].center
            dx, dy = self.nodes[k][0] - c[0], self.nodes[k][1] - c[1]
            return math.copysign(1.0, dx * direction[1] - dy * direction[0])

        for a, out in enumerate(self.edges):
            if a == 0:
                continue  # a path ends at the goal
            for b, length, zone, turn in out:
                if zone >= 0:
                    s = 1.0 if turn > 0 else -1.0
                    rev[state(b, s)].append((state(a, s), length, zone, turn))
                    continue
                d = (self.nodes[b][0] - self.nodes[a][0], self.nodes[b][1] - self.nodes[a][1])
                arrive = 0 if b == 0 else state(b, sense(b, d))
                rev[arrive].append((state(a, sense(a, d)), length, -1, 0.0))
        dist, prev = dijkstra(rev, 0)
        return np.array(dist).reshape(n, 2), prev

    def join(self, starts: np.ndarray) -> _Join:
        """The shortest way from each start (outside every zone) into the graph: every circle's two tangents
        tested at once, a chunk of starts at a time (memory: the chunk times the circles)."""
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        n = len(starts)
        goal = np.asarray(self.goal)
        centers = np.array([z.center for z in self.zones], dtype=float).reshape(-1, 2)
        radii = np.array([z.radius for z in self.zones]) - ZONE_TOLERANCE
        best = np.where(segments_clear(starts, np.broadcast_to(goal, starts.shape), centers, radii),
                        np.linalg.norm(starts - goal, axis=1), np.inf)
        out = _Join(best, np.isfinite(best), np.full(n, -1), np.zeros(n), np.zeros((n, 2)), np.zeros(n),
                    np.full(n, -1))
        circles = np.array([i for i in range(len(self.zones)) if len(self._circles[i][0])], dtype=int)
        step = max(1, JOIN_CHUNK // max(1, 2 * len(circles)))
        for s in range(0, n if len(circles) else 0, step):
            self._join_chunk(starts[s:s + step], circles, centers, radii, out, slice(s, s + step))
        return out

    def _join_chunk(self, p: np.ndarray, circles: np.ndarray, centers, radii, out: _Join, rows: slice) -> None:
        m, c = len(p), centers[circles]
        r = np.array([self.zones[i].radius for i in circles])
        u = p[:, None, :] - c[None]
        d = np.maximum(np.hypot(u[..., 0], u[..., 1]), r)
        # candidates (start, circle, side) in the order circle, then side +1 before -1: the first least wins
        a = np.arctan2(u[..., 1], u[..., 0])[..., None] + np.array([1.0, -1.0]) * np.arccos(r / d)[..., None]
        t = c[None, :, None, :] + r[None, :, None, None] * np.stack([np.cos(a), np.sin(a)], axis=-1)
        flat_p, flat_t = np.repeat(p, 2 * len(circles), axis=0), t.reshape(-1, 2)
        ok = (segments_clear(flat_p, flat_t, centers, radii) & points_free(flat_t, centers, radii)
              & in_box(flat_t, self.bounds)).reshape(m, len(circles), 2)
        node, arc = np.empty((m, len(circles), 2), dtype=int), np.empty((m, len(circles), 2))
        for k, i in enumerate(circles):
            for side in (0, 1):
                node[:, k, side], arc[:, k, side] = self.first_nodes(i, a[:, k, side], 1.0 - 2 * side)
        ok &= node >= 0
        length = np.where(ok, np.linalg.norm(p[:, None, None, :] - t, axis=-1) + r[None, :, None] * arc
                          + self.dist[np.maximum(node, 0)], np.inf).reshape(m, -1)
        pick = np.argmin(length, axis=1)
        row = np.arange(m)
        least = length[row, pick]
        better = least < out.length[rows]
        k, side = pick // 2, pick % 2
        sign = 1.0 - 2 * side
        idx = np.flatnonzero(better) + rows.start
        out.length[idx], out.straight[idx] = least[better], False
        out.zone[idx], out.side[idx] = circles[k[better]], sign[better]
        out.tangent[idx] = t[row, k, side][better]
        out.turn[idx] = (sign * arc[row, k, side])[better]
        out.node[idx] = node[row, k, side][better]

    def lengths(self, starts: np.ndarray) -> np.ndarray:
        return self.join(starts).length

    def first_targets(self, starts: np.ndarray) -> np.ndarray:
        """A point in the direction each start's shortest path first heads: the goal, its tangent point, or,
        from a start on the circle itself, a point ahead along the circle (the goal where none)."""
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        j = self.join(starts)
        target = np.where((j.straight | (j.zone < 0))[:, None], np.asarray(self.goal), j.tangent)
        on = ~j.straight & (j.zone >= 0) & (np.linalg.norm(target - starts, axis=1) < 1e-9)
        for k in np.flatnonzero(on):
            c = np.asarray(self.zones[j.zone[k]].center)
            radial = (starts[k] - c) / np.linalg.norm(starts[k] - c)
            target[k] = starts[k] + j.side[k] * np.array([-radial[1], radial[0]])
        return target

    def route(self, start) -> Route | None:
        """The exact shortest route from one start, legs and all."""
        return self.routes(np.array([start], dtype=float))[0]

    def routes(self, starts: np.ndarray) -> list[Route | None]:
        """The exact shortest routes from many starts (None where the goal cannot be reached)."""
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        j = self.join(starts)
        return [self._route(starts[k], j, k) for k in range(len(starts))]

    def _route(self, start, j: _Join, k: int) -> Route | None:
        if not np.isfinite(j.length[k]):
            return None
        start = (float(start[0]), float(start[1]))
        if j.straight[k]:
            return Route((Leg(-1, start, start, self.goal, float(j.length[k])),), float(j.length[k]), self.zones)
        i, t = int(j.zone[k]), (float(j.tangent[k, 0]), float(j.tangent[k, 1]))
        z = self.zones[i]
        a = math.atan2(t[1] - z.center[1], t[0] - z.center[0])
        legs = [Leg(-1, start, start, t, math.dist(start, t)),
                Leg(i, t, a, float(j.turn[k]), z.radius * abs(j.turn[k]))]
        node = int(j.node[k])
        while node != 0:
            b, zone, turn = self.toward[node]
            pa, pb = self.nodes[node][:2], self.nodes[b][:2]
            if zone < 0:
                legs.append(Leg(-1, pa, pa, pb, math.dist(pa, pb)))
            else:
                zz = self.zones[zone]
                legs.append(Leg(zone, pa, math.atan2(pa[1] - zz.center[1], pa[0] - zz.center[0]), turn,
                                zz.radius * abs(turn)))
            node = b
        return Route(tuple(leg for leg in legs if leg.length > 0 or leg.zone < 0), float(j.length[k]), self.zones)


def _candidates(goal, zones) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every node the graph may have, as points (N, 2) and their circles (N,; -1 the goal, node 0): the goal's
    two tangent points on each circle, then the (up to four) bitangents of each pair of circles; and the
    tangent segments between them, (K, 2) node indices. Vectorised over the circles and pairs."""
    c = np.array([z.center for z in zones], dtype=float).reshape(-1, 2)
    r = np.array([z.radius for z in zones], dtype=float)
    u = np.asarray(goal) - c
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.arctan2(u[:, 1], u[:, 0])[:, None] + np.array([1.0, -1.0]) * np.arccos(
            np.minimum(r / np.hypot(u[:, 0], u[:, 1]), 1.0))[:, None]
    goal_points = (c[:, None, :] + r[:, None, None] * np.stack([np.cos(a), np.sin(a)], axis=-1)).reshape(-1, 2)
    n_goal = len(goal_points)
    i, j = np.triu_indices(len(zones), 1)
    dx, dy = c[j, 0] - c[i, 0], c[j, 1] - c[i, 1]
    d, base = np.hypot(dx, dy), np.arctan2(dy, dx)
    with np.errstate(invalid="ignore", divide="ignore"):
        outer, inner = np.arccos((r[i] - r[j]) / d), np.arccos((r[i] + r[j]) / d)
    valid = np.stack([d > abs(r[i] - r[j])] * 2 + [d > r[i] + r[j]] * 2, axis=1)
    n_i = np.stack([base + outer, base - outer, base + inner, base - inner], axis=1)
    n_j = n_i + np.array([0.0, 0.0, math.pi, math.pi])
    pair, slot = np.nonzero(valid)
    ni, nj = n_i[pair, slot], n_j[pair, slot]
    zi, zj = i[pair], j[pair]
    p = c[zi] + r[zi, None] * np.column_stack([np.cos(ni), np.sin(ni)])
    q = c[zj] + r[zj, None] * np.column_stack([np.cos(nj), np.sin(nj)])
    points = np.concatenate([[goal], goal_points, np.stack([p, q], axis=1).reshape(-1, 2)])
    zone = np.concatenate([[-1], np.repeat(np.arange(len(zones)), 2), np.stack([zi, zj], axis=1).ravel()])
    first = 1 + n_goal + 2 * np.arange(len(p))
    seg = np.concatenate([np.column_stack([np.zeros(n_goal, dtype=int), 1 + np.arange(n_goal)]),
                          np.column_stack([first, first + 1])]).astype(np.int64)
    return points, zone.astype(np.int64), seg


def _solve(edges):
    """Dijkstra from the goal (node 0): distance to the goal of every node and its next step there (walked
    backwards, so from b the arc to k turns the other way)."""
    dist, prev = dijkstra(edges, 0)
    toward = [None if p is None else (p[0], p[1], -p[2]) for p in prev]
    return np.array(dist), toward


def goal_graph(scenario: Scenario) -> GoalGraph:
    """The graph of the scenario's goal, zones and bounds, built once (scenarios that differ only in start
    share it)."""
    return _goal_graph(tuple(scenario.goal), tuple(scenario.zones), cutting_bounds(scenario))


@lru_cache(maxsize=64)
def _goal_graph(goal, zones, bounds) -> GoalGraph:
    return GoalGraph(goal, zones, bounds)


def closed_form(scenario: Scenario) -> bool:
    """Whether the one-zone closed forms answer for the scenario: one zone, its circle inside the bounds."""
    return len(scenario.zones) == 1 and cutting_bounds(scenario) is None


def first_leg_headings(scenario: Scenario, positions: np.ndarray) -> np.ndarray:
    """Heading of the first leg of the free vehicle's exact shortest path from each position to the goal: the
    start heading of the turn-limited vehicle's shortest path when its start heading is free (every zone at
    least as wide as the turn), and what ``start_heading = "auto"`` means. Straight at the goal where the goal
    cannot be reached."""
    goal = np.asarray(scenario.goal, dtype=float)
    if not closed_form(scenario):
        target = goal_graph(scenario).first_targets(positions)
        return np.arctan2(target[:, 1] - positions[:, 1], target[:, 0] - positions[:, 0])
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
