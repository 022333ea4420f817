"""The wrap bound's window: the few links of a path of the step vehicle that must go round one zone, and the
length F that a path through them needs beyond n steps."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nogo.geometry import ZONE_TOLERANCE
from nogo.scenario import Scenario, Zone
from nogo.shortest.oracle import round_length
from nogo.vehicles.step_optimum.intervals import TWO_PI, _clear, geo

WINDOWS = (3, 4)
"""Window sizes (links) tried by default, in turn (``StepOptimumConfig.wrap_windows``), each alone and then with
the first link: three capture the loss where the wrap is short and cost least, four capture more."""
EXTENT = 200.0
"""How far beyond the zone's edge the crossing radius ranges (checked: farther, the path is too long)."""
CHUNK = 100_000
"""Boxes bounded at once (numpy arrays of a few hundred bytes each, several dozen of them)."""
SAMPLES = np.linspace(0.0, 1.0, 5)
"""Points along each link tested for certainly lying inside the zone."""


# ---- the window ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Window:
    """One window problem, in the frame where the zone is at the origin and the short way round it is
    anticlockwise."""

    start: np.ndarray
    goal: np.ndarray
    radius: float
    length: float
    goal_radius: float
    n: int
    m: int
    max_turn: float
    beta: float
    lead: float | None = None
    """The start heading (this frame), where the window counts the path's first link too: its turn is the
    last parameter and F's part from the start is L + geo(v_1, v_0) (item 5); None: geo(s, v_0)."""

    @property
    def h(self) -> int:
        """The window's link that crosses the ray."""
        return self.m // 2

    @property
    def sector(self) -> float:
        """The most a link clear of the zone turns about its centre (:func:`_sector`)."""
        return _sector(self.length, self.radius)

    @property
    def column(self) -> dict[int, int]:
        """The parameter (column) of each link's turn: 3, 4, ... for the links after the crossing one, then
        those before it."""
        after, before = _links(self.m)
        return {link: 3 + k for k, link in enumerate(after + before)}

    @property
    def root(self) -> tuple[np.ndarray, np.ndarray]:
        """The parameters' ranges (lo, hi), each (m + 2,): the polar angle theta and radius r of the crossing
        link's end (vertex h + 1), that link's heading psi less theta + pi / 2 (0: along the circle through
        it, anticlockwise), then the turns."""
        turns = self.m - 1 + (self.lead is not None)
        lo = np.array([self.beta, self.radius, -math.pi / 2] + [-self.max_turn] * turns)
        hi = np.array([self.beta + self.sector, self.radius + EXTENT + self.length, math.pi / 2] +
                      [self.max_turn] * turns)
        return lo, hi

    def first_ends(self, turns: np.ndarray) -> np.ndarray:
        """The ends of the path's first link (N, 2) after its turns (lead windows)."""
        return self.start + self.length * np.column_stack([np.cos(self.lead + turns), np.sin(self.lead + turns)])

    @property
    def const(self) -> float:
        """F's constant part, (m - n) L - r_G."""
        return (self.m - self.n) * self.length - self.goal_radius


def _sector(length: float, radius: float) -> float:
    """The most a link of ``length`` clear of a disc of ``radius`` turns about its centre, 2 atan(L / (2 R)):
    the end of the link that crosses the ray lies within this angle past it."""
    return 2 * math.atan(length / (2 * radius))


def _round_trip(s: np.ndarray, g: np.ndarray, radius: float, sign: int) -> tuple[float, float, float]:
    """The length from s to g round the disc the way ``sign`` (+1 anticlockwise) with the tangent lines and
    the arc, the arc's angle (<= 0: the segment is clear that way) and where it starts (polar angle)."""
    rs, rg = np.linalg.norm(s), np.linalg.norm(g)
    ps, pg = math.atan2(s[1], s[0]), math.atan2(g[1], g[0])
    sweep = (sign * (pg - ps)) % TWO_PI
    arc = sweep - math.acos(radius / rs) - math.acos(radius / rg)
    return float(round_length(rs, rg, sweep, radius)), arc, sign * ps + math.acos(radius / rs)


def _window(scenario: Scenario, start, zone: Zone, n: int, m: int, heading: float | None = None) -> _Window | None:
    """The window problem of ``m`` links round ``zone`` for paths of at most ``n`` steps, or None where the
    argument does not apply (the module docstring's conditions); with ``heading``, the start's, the window
    that counts the first link too (None also where that link might be in the window, or where it can turn
    onto the free path's first leg and so need lose nothing)."""
    radius = zone.radius - 10 * ZONE_TOLERANCE
    goal_radius = scenario.goal_radius + 10 * ZONE_TOLERANCE
    L = scenario.step_length
    s = np.asarray(start, dtype=float) - zone.center
    g = np.asarray(scenario.goal, dtype=float) - zone.center
    rs, rg = np.linalg.norm(s), np.linalg.norm(g)
    if rs <= radius or rg <= radius + goal_radius:
        return None
    ways = sorted([(*_round_trip(s, g, radius, sign), sign) for sign in (1, -1)])
    (_, arc, t0, sign), (other, _, _, _) = ways
    if arc <= 0 or other - goal_radius <= n * L:
        return None  # the short way is clear of the zone, or the other way is short enough to take
    if sign < 0:  # mirror: the short way anticlockwise
        s, g = s * np.array([1.0, -1.0]), g * np.array([1.0, -1.0])
    h = m // 2
    beta = t0 + arc / 2 + (h + 0.5 - m / 2) * _sector(L, radius)
    ray = np.array([math.cos(beta), math.sin(beta)])
    goal_angle = math.atan2(s[1], s[0]) + (math.atan2(g[1], g[0]) - math.atan2(s[1], s[0])) % TWO_PI
    if beta >= goal_angle - math.asin(goal_radius / rg):
        return None  # the ray passes through the neighbourhood: a path need not cross it

    def to_ray(p):
        return float(np.linalg.norm(p - max(radius, float(p @ ray)) * ray))

    if to_ray(s) <= h * L or to_ray(g) - goal_radius <= (m - h) * L:
        return None  # the window would not fit between the start, the ray and the neighbourhood
    far = radius + EXTENT
    x = far * ray
    slope = (far - ray @ s) / np.linalg.norm(x - s) + (far - ray @ g) / np.linalg.norm(x - g)
    if np.linalg.norm(x - s) + np.linalg.norm(x - g) - goal_radius <= n * L or slope < 0:
        return None  # crossings beyond EXTENT are not shown too long (convex in rho, rising there)
    if heading is None:
        return _Window(s, g, radius, L, goal_radius, n, m, scenario.max_turn, beta)
    lead = -heading if sign < 0 else heading
    to_tangent = radius * np.array([math.cos(t0), math.sin(t0)]) - s  # where the free path meets D
    turn = (math.atan2(to_tangent[1], to_tangent[0]) - lead + math.pi) % TWO_PI - math.pi
    if to_ray(s) <= (h + 1) * L or abs(turn) <= scenario.max_turn:
        return None  # the first link might be in the window, or it can turn onto the free path: nothing to add
    return _Window(s, g, radius, L, goal_radius, n, m, scenario.max_turn, beta, lead)


def _links(m: int) -> tuple[list[int], list[int]]:
    """The window's links after the crossing one and before it (in the order their turns are parameters
    3, 4, ...)."""
    h = m // 2
    return list(range(h + 1, m)), list(range(h - 1, -1, -1))


def _vertices(w: _Window, params: np.ndarray) -> list[np.ndarray]:
    """The windows' vertices v_0 ... v_m (each (N, 2)) for their parameters."""
    m, h, L, column = w.m, w.h, w.length, w.column
    psi = {h: params[:, 0] + params[:, 2] + math.pi / 2}
    for link in range(h + 1, m):
        psi[link] = psi[link - 1] + params[:, column[link]]
    for link in range(h - 1, -1, -1):
        psi[link] = psi[link + 1] - params[:, column[link]]
    e = {link: np.column_stack([np.cos(psi[link]), np.sin(psi[link])]) for link in range(m)}
    vert = [None] * (m + 1)
    vert[h + 1] = params[:, 1:2] * np.column_stack([np.cos(params[:, 0]), np.sin(params[:, 0])])
    for link in range(h + 1, m):
        vert[link + 1] = vert[link] + L * e[link]
    for link in range(h, -1, -1):
        vert[link] = vert[link + 1] - L * e[link]
    return vert


def _value(w: _Window, params: np.ndarray, clear: bool = False) -> np.ndarray:
    """F at windows given by their parameters; with ``clear``, +inf where a link enters the zone (so that only
    real windows can end the proof)."""
    vert = _vertices(w, params)
    f = _f(w, params, vert)
    if clear:
        for link in range(w.m):
            f = np.where(_clear(vert[link], vert[link + 1], w.radius), f, np.inf)
    return f


def _f(w: _Window, params: np.ndarray, vert: list[np.ndarray]) -> np.ndarray:
    """F at windows given by their parameters and vertices."""
    n = len(vert[0])
    if w.lead is None:
        start = geo(np.broadcast_to(w.start, (n, 2)), vert[0], w.radius)
    else:
        start = w.length + geo(w.first_ends(params[:, w.m + 2]), vert[0], w.radius)
    return start + geo(vert[w.m], np.broadcast_to(w.goal, (n, 2)), w.radius) + w.const


def _clearances(w: _Window, vert: list[np.ndarray], fractions: np.ndarray) -> np.ndarray:
    """c_j = |w_j| - R, w_j the point a fraction t_j along link j, for windows given by their vertices
    (fractions and result (N, m))."""
    return np.column_stack([np.linalg.norm(vert[j] + fractions[:, j:j + 1] * (vert[j + 1] - vert[j]), axis=1)
                            for j in range(w.m)]) - w.radius
