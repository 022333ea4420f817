"""The wrap bound: no path of the step vehicle of at most n steps reaches the goal's neighbourhood, proven
from the few steps that must go round one zone (:func:`wrap_refutes`).

The derivation: the docs site, `derivations/wrap-bound.md`."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, segment_point_distance
from nogo.planners.exact import round_length
from nogo.scenario import Scenario, Zone
from nogo.vehicle import initial_heading

TWO_PI = 2 * math.pi
ORIGIN = np.zeros((1, 2))
WINDOWS = (3, 4)
"""Window sizes (links) tried by default, in turn (``VehicleConfig.wrap_windows``), each alone and then with
the first link. Three links capture the loss where the wrap is short and cost least; four capture more (two of
the paper grid's starts need them: 2.1 and 1.8 million boxes, 20 and 21 s); each link more adds a dimension
to the search."""
EXTENT = 200.0
"""How far beyond the zone's edge the crossing radius ranges (checked: farther, the path is too long)."""
CHUNK = 100_000
"""Boxes bounded at once (numpy arrays of a few hundred bytes each, several dozen of them)."""
SAMPLES = np.linspace(0.0, 1.0, 5)
"""Points along each link tested for certainly lying inside the zone."""


# ---- interval arithmetic on arrays ------------------------------------------------------------------------

def _icos(lo, hi):
    """cos over [lo, hi] (arrays of intervals)."""
    a, b = np.cos(lo), np.cos(hi)
    has_max = np.floor(hi / TWO_PI) * TWO_PI >= lo  # a multiple of 2 pi inside (always over 2 pi or more)
    has_min = np.floor((hi - math.pi) / TWO_PI) * TWO_PI + math.pi >= lo
    return np.where(has_min, -1.0, np.minimum(a, b)), np.where(has_max, 1.0, np.maximum(a, b))


def _isin(lo, hi):
    return _icos(lo - math.pi / 2, hi - math.pi / 2)


def _imul(alo, ahi, blo, bhi):
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    return np.minimum(np.minimum(p1, p2), np.minimum(p3, p4)), np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))


@dataclass
class _IVec:
    """Interval vectors: x in [xlo, xhi], y in [ylo, yhi] (arrays)."""

    xlo: np.ndarray
    xhi: np.ndarray
    ylo: np.ndarray
    yhi: np.ndarray

    def __add__(self, o: _IVec) -> _IVec:
        return _IVec(self.xlo + o.xlo, self.xhi + o.xhi, self.ylo + o.ylo, self.yhi + o.yhi)

    def __sub__(self, o: _IVec) -> _IVec:
        return _IVec(self.xlo - o.xhi, self.xhi - o.xlo, self.ylo - o.yhi, self.yhi - o.ylo)

    def scaled(self, k: float) -> _IVec:  # k >= 0
        return _IVec(k * self.xlo, k * self.xhi, k * self.ylo, k * self.yhi)

    def times(self, lo, hi) -> _IVec:
        """Times the scalar interval [lo, hi]."""
        x, y = _imul(self.xlo, self.xhi, lo, hi), _imul(self.ylo, self.yhi, lo, hi)
        return _IVec(x[0], x[1], y[0], y[1])

    def dot(self, o: _IVec):
        a, b = _imul(self.xlo, self.xhi, o.xlo, o.xhi), _imul(self.ylo, self.yhi, o.ylo, o.yhi)
        return a[0] + b[0], a[1] + b[1]

    def replaced(self, o: _IVec, where) -> _IVec:
        """``o`` where ``where``, else self."""
        return _IVec(np.where(where, o.xlo, self.xlo), np.where(where, o.xhi, self.xhi),
                     np.where(where, o.ylo, self.ylo), np.where(where, o.yhi, self.yhi))

    def hull(self, o: _IVec, where) -> _IVec:
        """The hull with ``o`` where ``where``, else self."""
        return _IVec(np.where(where, np.minimum(self.xlo, o.xlo), self.xlo),
                     np.where(where, np.maximum(self.xhi, o.xhi), self.xhi),
                     np.where(where, np.minimum(self.ylo, o.ylo), self.ylo),
                     np.where(where, np.maximum(self.yhi, o.yhi), self.yhi))


def _total(vecs, n: int) -> _IVec:
    """The sum of interval vectors (over ``n`` boxes; the zero vector for none)."""
    out = _IVec(*([np.zeros(n)] * 4))
    for v in vecs:
        out = out + v
    return out


def _unit(lo, hi) -> _IVec:
    """The unit vectors at angles in [lo, hi]."""
    c, s = _icos(lo, hi), _isin(lo, hi)
    return _IVec(c[0], c[1], s[0], s[1])


def _unit_and_normal(lo, hi) -> tuple[_IVec, _IVec]:
    """The unit vectors at angles in [lo, hi] and their derivatives d/dpsi, (-sin, cos)."""
    c, s = _icos(lo, hi), _isin(lo, hi)
    return _IVec(c[0], c[1], s[0], s[1]), _IVec(-s[1], -s[0], c[0], c[1])


def _radii(b: _IVec):
    """Least and largest distance from the origin over the boxes."""
    nx, ny = np.clip(0.0, b.xlo, b.xhi), np.clip(0.0, b.ylo, b.yhi)
    return np.hypot(nx, ny), np.hypot(np.maximum(-b.xlo, b.xhi), np.maximum(-b.ylo, b.yhi))


def _angles(view, b: _IVec):
    """The angles of the boxes seen from ``view``: (lo, hi), and where unknown (the box may hold the point, or
    spans pi or more) the whole circle. The extreme directions pass through two corners, picked by where the
    box lies: above or below the point (then the corners at the larger and the smaller x), else right or left
    of it (the corners at the nearer x), so two arctangents a box."""
    x0, x1, y0, y1 = b.xlo - view[0], b.xhi - view[0], b.ylo - view[1], b.yhi - view[1]
    above, below, right = y0 > 0, y1 < 0, x0 > 0
    # the clockwise-most corner (lo) and the anticlockwise-most (hi)
    lo_x = np.where(above, x1, np.where(below, x0, np.where(right, x0, x1)))
    lo_y = np.where(above, np.where(x1 >= 0, y0, y1), np.where(below, np.where(x0 <= 0, y1, y0),
                                                                np.where(right, y0, y1)))
    hi_x = np.where(above, x0, np.where(below, x1, np.where(right, x0, x1)))
    hi_y = np.where(above, np.where(x0 <= 0, y0, y1), np.where(below, np.where(x1 >= 0, y1, y0),
                                                                np.where(right, y1, y0)))
    lo, hi = np.arctan2(lo_y, lo_x), np.arctan2(hi_y, hi_x)
    hi = lo + (hi - lo) % TWO_PI
    holds = ~(above | below | right | (x1 < 0))
    unknown = holds | (hi - lo >= math.pi)
    return np.where(unknown, -math.pi, lo), np.where(unknown, math.pi, hi), unknown


# ---- the shortest length round one disc at the origin -----------------------------------------------------

def _clear(p: np.ndarray, q: np.ndarray, radius: float) -> np.ndarray:
    """Whether each segment p -> q (N, 2) stays at least ``radius`` from the origin."""
    return segment_point_distance(p, q, ORIGIN)[:, 0] >= radius


def geo(p: np.ndarray, q: np.ndarray, radius: float) -> np.ndarray:
    """Shortest length from p to q (N, 2) round the disc of ``radius`` at the origin: the segment where it is
    clear, else the tangents and the arc between them (the shorter way, :func:`round_length`); the segment is
    clear exactly where that arc would be <= 0. A point inside the disc counts as its radial projection on the
    edge: an extension that is continuous and whose gradient is the projection's, radius / r times the
    tangential part."""
    rp, rq = np.linalg.norm(p, axis=1), np.linalg.norm(q, axis=1)
    p = p * np.maximum(radius / np.maximum(rp, 1e-300), 1.0)[:, None]
    q = q * np.maximum(radius / np.maximum(rq, 1e-300), 1.0)[:, None]
    rp, rq = np.maximum(rp, radius), np.maximum(rq, radius)
    ang = np.arccos(np.clip((p * q).sum(1) / (rp * rq), -1.0, 1.0))
    clear = ang <= np.arccos(radius / rp) + np.arccos(radius / rq)
    return np.where(clear, np.linalg.norm(q - p, axis=1), round_length(rp, rq, ang, radius))


def _gradient(view: _IVec, radius: float, b: _IVec) -> tuple[_IVec, tuple[np.ndarray, np.ndarray]]:
    """Enclosures over the boxes of v, and of the start p in the boxes ``view``, of the gradient of v ->
    geo(p, v), the unit direction in which the shortest path from p arrives at v, straight (from p) or after
    the tangent point behind v on either way round, each included unless excluded for the whole box; and of
    the derivative of geo(p, v) as v turns about the origin (d/da at a = 0 of geo(p, rot(a) v), (lo, hi)): the
    gradient's component along J v, which is the signed distance from the origin of the line on which the path
    arrives, so +radius (-radius) round the disc anticlockwise (clockwise), where geo = ... + radius * (the
    angle from p to v), inside the disc too, whatever the direction's enclosure. geo is symmetric, so with the
    boxes swapped this also encloses its gradient in p (the direction in which the path from v arrives at p).
    Where a start may lie in the disc, neither way nor the straight line is excluded, and its box is widened
    to hold its projection on the edge, from which the straight line then starts."""
    rv_lo, rv_hi = _radii(view)
    if (rv_lo < radius).any():
        vlo, vhi, _ = _angles((0.0, 0.0), view)
        view = view.hull(_unit(vlo, vhi).scaled(radius), rv_lo < radius)
        rv_lo, rv_hi = _radii(view)
    outside = rv_lo > radius
    rv_in = np.maximum(rv_lo, radius)
    half_min, half_max = np.arcsin(radius / np.maximum(rv_hi, radius)), np.arcsin(radius / rv_in)
    tangent = np.sqrt(np.maximum(rv_hi * rv_hi - radius * radius, 0.0))
    diff = b - view  # every direction from a start to a point of b
    alo, ahi, unknown = _angles((0.0, 0.0), diff)
    do_lo, do_hi, _ = _angles((0.0, 0.0), _IVec(-view.xhi, -view.xlo, -view.yhi, -view.ylo))  # to the origin
    rel_lo = (alo - do_hi + math.pi) % TWO_PI - math.pi
    rel_hi = rel_lo + (ahi - alo) + (do_hi - do_lo)
    in_cone = outside & ~unknown & (rel_lo > -half_min) & (rel_hi < half_min)
    out_cone = outside & ~unknown & (((rel_lo >= half_max) & (rel_hi <= TWO_PI - half_max)) |
                                     (rel_hi <= -half_max))
    near, far = _radii(diff)
    plo, phi, punknown = _angles((0.0, 0.0), b)
    vp_lo, vp_hi, _ = _angles((0.0, 0.0), view)
    th_lo = (plo - vp_hi) % TWO_PI
    th_hi = th_lo + (phi - plo) + (vp_hi - vp_lo)
    rlo, rhi = _radii(b)
    inner = rlo < radius  # points inside count as their projections, hidden where their angle is larger
    seen = np.arccos(radius / np.maximum(rv_hi, radius))
    hidden = outside & ~punknown & (th_lo > seen) & (th_hi < TWO_PI - seen)
    blocked = in_cone & (near >= tangent) & (~inner | hidden)  # every start meets the disc on the way
    clear = out_cone | (outside & (far <= rv_lo - radius))     # none does (so no point inside)
    ccw = ~clear & (punknown | (th_lo < math.pi) | (th_hi > TWO_PI))  # the anticlockwise way may be shorter
    cw = ~clear & (punknown | (th_hi > math.pi))
    ac_lo, ac_hi = np.arccos(radius / np.maximum(rlo, radius)), np.arccos(radius / np.maximum(rhi, radius))
    a_ccw = _unit(plo - ac_hi + math.pi / 2, phi - ac_lo + math.pi / 2)  # leaving the tangent point behind v
    a_cw = _unit(plo + ac_lo - math.pi / 2, phi + ac_hi - math.pi / 2)
    first = _unit(alo, ahi)  # straight from a start; where every segment is blocked, a way round that applies
    for way, use in ((a_cw, blocked & ~ccw), (a_ccw, blocked & ccw)):
        first = first.replaced(way, use)
    out = first.hull(a_ccw, ccw).hull(a_cw, cw)
    # straight to a point's projection on the edge, R (cos, sin)(theta): the direction u' there, of which the
    # gradient keeps the part along the edge, (u' . e_theta) e_theta, e_theta at theta + pi / 2
    projected = inner & ~blocked
    along_lo, along_hi = np.zeros_like(rlo), np.zeros_like(rlo)
    if projected.any():
        k = np.flatnonzero(projected)
        edge = _unit(plo[k], phi[k]).scaled(radius)
        ulo, uhi, _ = _angles((0.0, 0.0), edge - _IVec(view.xlo[k], view.xhi[k], view.ylo[k], view.yhi[k]))
        along_lo[k], along_hi[k] = _icos(ulo - phi[k] - math.pi / 2, uhi - plo[k] - math.pi / 2)
    out = out.hull(_unit(plo + math.pi / 2, phi + math.pi / 2).times(along_lo, along_hi), projected)
    whole = punknown & ~clear
    ones = np.ones_like(rlo)
    out = out.replaced(_IVec(-ones, ones, -ones, ones), whole)
    # inside the disc the extension's gradient is radius / r times the unit: a factor in [1, radius / r_least]
    out = out.times(np.ones_like(rlo), np.where(rlo < radius, radius / np.maximum(rlo, radius / 2), 1.0))
    # turning v: straight from p, the signed distance of the line p -> v from the origin, p x v / |v - p| =
    # -|p| sin(angle of v - p less that of -p); round the disc +radius or -radius
    s_lo, s_hi = _isin(alo - do_hi, ahi - do_lo)
    straight_lo, straight_hi = _imul(-rv_hi, -rv_lo, s_lo, s_hi)
    spin_lo, spin_hi = np.where(blocked, np.inf, straight_lo), np.where(blocked, -np.inf, straight_hi)
    for way, sign in ((ccw, 1.0), (cw, -1.0)):
        spin_lo = np.where(way, np.minimum(spin_lo, sign * radius), spin_lo)
        spin_hi = np.where(way, np.maximum(spin_hi, sign * radius), spin_hi)
    spin_lo = np.where(projected, np.minimum(spin_lo, radius * along_lo), spin_lo)  # R (u' . e_theta)
    spin_hi = np.where(projected, np.maximum(spin_hi, radius * along_hi), spin_hi)
    return out, (spin_lo, spin_hi)


def _point(p, n: int) -> _IVec:
    """The point p as n degenerate boxes."""
    x, y = np.full(n, float(p[0])), np.full(n, float(p[1]))
    return _IVec(x, x, y, y)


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


def _search(w: _Window, budget: int) -> tuple[bool | None, int]:
    """Branch and bound over the window's parameters: (True, boxes) proven, (False, boxes) where a window clear
    of the zone has F <= 0 (the bound cannot show it), (None, boxes) out of budget."""
    lo, hi = w.root
    scale = hi - lo
    used, stack = 0, [(lo[None], hi[None])]
    while stack:  # depth first, CHUNK boxes at a time: the open boxes stay few whatever the budget
        lo, hi = stack.pop()
        if len(lo) > CHUNK:
            stack.append((lo[CHUNK:], hi[CHUNK:]))
            lo, hi = lo[:CHUNK], hi[:CHUNK]
        used += len(lo)
        if used > budget:
            return None, used
        bound, inside, contribution = _bounds(w, lo, hi)
        keep = (bound <= 0) & ~inside
        if np.any(_value(w, ((lo + hi) / 2)[keep], clear=True) <= 0):  # (elsewhere F(c) >= bound > 0)
            return False, used
        lo, hi, contribution = lo[keep], hi[keep], contribution[keep]
        if not len(lo):
            continue
        rows = np.arange(len(lo))
        j = np.where(np.isfinite(bound[keep]), np.argmax(contribution, axis=1), np.argmax((hi - lo) / scale, axis=1))
        cut = (lo[rows, j] + hi[rows, j]) / 2
        lo2, hi2 = lo.copy(), hi.copy()
        hi[rows, j] = cut
        lo2[rows, j] = cut
        stack.append((np.vstack([lo, lo2]), np.vstack([hi, hi2])))
    return True, used


@dataclass
class _Chain:
    """Enclosures over boxes of window parameters: each link's direction e_j and its derivative de_j (by
    link), the vertices v_0 ... v_m and the outward unit n at the crossing link's end (the derivative of
    every vertex in r)."""

    e: dict
    de: dict
    vert: list
    normal: _IVec


def _chain(w: _Window, lo: np.ndarray, hi: np.ndarray) -> _Chain:
    """The window's links and vertices enclosed over the boxes [lo, hi]."""
    m, h, L = w.m, w.h, w.length
    after, before = _links(m)
    column = w.column
    psi = {h: (lo[:, 0] + lo[:, 2] + math.pi / 2, hi[:, 0] + hi[:, 2] + math.pi / 2)}  # the headings' intervals
    for link in after:
        j = column[link]
        psi[link] = (psi[link - 1][0] + lo[:, j], psi[link - 1][1] + hi[:, j])
    for link in before:
        j = column[link]
        psi[link] = (psi[link + 1][0] - hi[:, j], psi[link + 1][1] - lo[:, j])
    e, de = {}, {}
    for link in range(m):
        e[link], de[link] = _unit_and_normal(*psi[link])
    normal = _unit(lo[:, 0], hi[:, 0])
    vert = [None] * (m + 1)
    vert[h + 1] = normal.times(lo[:, 1], hi[:, 1])
    for link in range(h + 1, m):
        vert[link + 1] = vert[link] + e[link].scaled(L)
    for link in range(h, -1, -1):
        vert[link] = vert[link + 1] - e[link].scaled(L)
    return _Chain(e, de, vert, normal)


def _bounds(w: _Window, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For boxes [lo, hi] of the window's parameters: a lower bound of F over the windows clear of the zone in
    each (-inf where none is computed), whether every window in it enters the zone, and each parameter's share
    of the bound's slack (where to split)."""
    m, h, L, R = w.m, w.h, w.length, w.radius
    after, before = _links(m)
    c = (lo + hi) / 2
    n_box = len(lo)
    chain = _chain(w, lo, hi)
    e, de, vert = chain.e, chain.de, chain.vert
    zeros = np.zeros(n_box)
    # a link certainly inside the zone somewhere: every window in the box enters it
    inside = np.zeros(n_box, dtype=bool)
    for link in range(m):
        for t in SAMPLES:  # from the vertex nearer the crossing link's end, whose enclosure is tighter
            point = (vert[link] + e[link].scaled(t * L) if link > h
                     else vert[link + 1] - e[link].scaled((1 - t) * L))
            inside |= np.hypot(np.maximum(-point.xlo, point.xhi), np.maximum(-point.ylo, point.yhi)) < R
    # F's partial derivatives, enclosed: grad geo at v_0 (from the start) and at v_m (to the goal); in theta
    # the window turns about the zone's centre, which moves geo by +R and -R where both wrap: exactly 0
    if w.lead is None:
        start = _point(w.start, n_box)
    else:  # from the first link's end, whose turn moves it along its arc of radius L round the start
        k = m + 2
        e_first, de_first = _unit_and_normal(w.lead + lo[:, k], w.lead + hi[:, k])
        start = _point(w.start, n_box) + e_first.scaled(L)
        g_first = _gradient(vert[0], R, start)[0]  # geo's gradient in its start: the path from v_0 arriving
    g0, spin0 = _gradient(start, R, vert[0])
    gm, spinm = _gradient(_point(w.goal, n_box), R, vert[m])
    zero = _IVec(zeros, zeros, zeros, zeros)

    def total(vecs):
        return _total(vecs, n_box)

    columns = [(chain.normal, chain.normal),
               (zero - total(de[q] for q in range(h + 1)).scaled(L),
                total(de[q] for q in range(h + 1, m)).scaled(L))]
    for link in after:
        columns.append((zero, total(de[q] for q in range(link, m)).scaled(L)))
    for link in before:
        columns.append((total(de[q] for q in range(link + 1)).scaled(L), zero))
    width = hi - lo
    grad = [(spin0[0] + spinm[0], spin0[1] + spinm[1])]
    for j0, jm in columns:
        a, b = g0.dot(j0), gm.dot(jm)
        grad.append((a[0] + b[0], a[1] + b[1]))
    if w.lead is not None:
        grad.append(g_first.dot(de_first.scaled(L)))
    contribution = np.column_stack([np.maximum(-d_lo, d_hi) for d_lo, d_hi in grad]) * width / 2
    point, loss = _baumann(grad, lo, hi)
    bound = _value(w, point) - loss  # (F at Baumann's point: the lead's turn in it too)
    # the links' clearances c_j = |w_j| - R at the point w_j of each closest to the zone at the box's centre
    centre = _vertices(w, c)
    fractions = _closest_fractions(centre)
    at_centre = _clearances(w, centre, fractions)
    dc = _clearance_columns(w, fractions, chain, lo, hi)
    for j in range(m):  # every window in the box has w_j inside the zone
        inside |= at_centre[:, j] + sum(np.maximum(-d_lo, d_hi) * width[:, k] / 2
                                        for k, (d_lo, d_hi) in enumerate(dc[j])) < 0
    deep = (_radii(vert[0])[0] < R / 2) | (_radii(vert[m])[0] < R / 2) | \
        (_radii(start)[0] < R / 2)  # the extension's gradient bound
    bound = np.where(deep, -np.inf, bound)
    # the Lagrangian, for the boxes left open
    rows = np.flatnonzero((bound <= 0) & ~inside & ~deep)
    grad, dc = [(a[rows], b[rows]) for a, b in grad], [[(a[rows], b[rows]) for a, b in col] for col in dc]
    lam = _multipliers(grad, dc, at_centre[rows], width[rows])
    grad_l = [(d_lo - sum(lam[:, j] * dc[j][k][1] for j in range(m)),
               d_hi - sum(lam[:, j] * dc[j][k][0] for j in range(m))) for k, (d_lo, d_hi) in enumerate(grad)]
    point, loss = _baumann(grad_l, lo[rows], hi[rows])
    vert_l = _vertices(w, point)
    lagrangian = _f(w, point, vert_l) - (lam * _clearances(w, vert_l, fractions[rows])).sum(1) - loss
    bound[rows] = np.maximum(bound[rows], lagrangian)
    if m >= 4:  # the inner window, without the first and the last link: F >= its F at clear windows
        rows = np.flatnonzero((bound <= 0) & ~inside & ~deep)
        sub = [0, 1, 2] + [w.column[link] for link in range(h + 1, m - 1)] + \
            [w.column[link] for link in range(h - 1, 0, -1)] + ([m + 2] if w.lead is not None else [])
        inner_bound, inner_inside, _ = _bounds(replace(w, m=m - 2), lo[rows][:, sub], hi[rows][:, sub])
        bound[rows] = np.maximum(bound[rows], inner_bound)
        inside[rows] |= inner_inside
    return bound, inside, contribution


def _links(m: int) -> tuple[list[int], list[int]]:
    """The window's links after the crossing one and before it (in the order their turns are parameters
    3, 4, ...)."""
    h = m // 2
    return list(range(h + 1, m)), list(range(h - 1, -1, -1))


def _baumann(grad: list, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mean value form's expansion point p in each box and the most its linear part can take off the
    value there, given enclosures [a_k, b_k] of the partial derivatives (widened to hold 0): Baumann's point
    p_k = lo_k + (-a_k) (hi_k - lo_k) / (b_k - a_k), where min over the box of D (x_k - p_k), D in [a_k, b_k],
    is b_k (lo_k - p_k) = a_k (hi_k - p_k); the low face where the function rises over the box, the high one
    where it falls."""
    width = hi - lo
    point, loss = lo.copy(), np.zeros(len(lo))
    for k, (d_lo, d_hi) in enumerate(grad):
        d_lo, d_hi = np.minimum(d_lo, 0.0), np.maximum(d_hi, 0.0)
        span = d_hi - d_lo
        ok = span > 0
        t = np.where(ok, -d_lo / np.where(ok, span, 1.0), 0.5)
        point[:, k] = lo[:, k] + t * width[:, k]
        loss += np.where(ok, d_hi * t * width[:, k], 0.0)
    return point, loss


def _closest_fractions(vert: list[np.ndarray]) -> np.ndarray:
    """For each link of each window (N, m), given its vertices, the fraction along it of its point closest to
    the zone's centre."""
    out = []
    for j in range(len(vert) - 1):
        p, d = vert[j], vert[j + 1] - vert[j]
        out.append(np.clip(-(p * d).sum(1) / (d * d).sum(1), 0.0, 1.0))
    return np.column_stack(out)


def _clearance_columns(w: _Window, fractions: np.ndarray, chain: _Chain, lo: np.ndarray,
                       hi: np.ndarray) -> list[list[tuple]]:
    """Enclosures over the boxes of the partial derivatives of c_j = |w_j| - R, w_j the point a fraction t_j
    along link j: dc_j / dx_k = (w_j / |w_j|) . dw_j / dx_k, [j][k] -> (lo, hi). In theta every point turns
    about the zone's centre, so |w_j| does not change (exactly 0); in r every point moves along n; psi turns
    the window about the crossing link's end A = v_{h+1}, where w_j - A = L sum_{h<q<j} e_q + t L e_j after
    it and -L sum_{j<q<=h} e_q - (1 - t) L e_j up to it. A turn of a link a after the crossing one turns the
    links from a on, of a link b before it those up to b."""
    m, h, L = w.m, w.h, w.length
    e, de, vert = chain.e, chain.de, chain.vert
    zero = _total((), len(lo))

    def legs(qs):
        return _total((de[q] for q in qs), len(lo)).scaled(L)

    out = []
    for j in range(m):
        t = fractions[:, j]
        if j > h:
            wj = vert[j] + e[j].times(t * L, t * L)
            d_psi = legs(range(h + 1, j)) + de[j].times(t * L, t * L)
        else:
            wj = vert[j + 1] - e[j].times((1 - t) * L, (1 - t) * L)
            d_psi = zero - legs(range(j + 1, h + 1)) - de[j].times((1 - t) * L, (1 - t) * L)
        cols = [chain.normal, d_psi] + [zero] * (m - 1)
        for link, k in w.column.items():
            if h < link <= j:
                cols[k - 1] = legs(range(link, j)) + de[j].times(t * L, t * L)
            elif j <= link < h:
                cols[k - 1] = legs(range(j + 1, link + 1)) + de[j].times((1 - t) * L, (1 - t) * L)
        unit = _unit(*_angles((0.0, 0.0), wj)[:2])
        none = [(np.zeros(len(lo)), np.zeros(len(lo)))]
        out.append(none + [unit.dot(col) for col in cols] + none * (w.lead is not None))  # (the lead: 0)
    return out


def _multipliers(grad: list, dc: list, at_centre: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Lagrange multipliers lambda >= 0 (N, m) for the links whose zone edge may cross the box: the least
    squares fit of F's gradient at the box's centre by the clearances' gradients (midpoints of the
    enclosures, in units of the box's widths), negative ones dropped (three passes). Any lambda >= 0 gives a
    valid bound; these make F - lambda . c flat to first order at a minimum of F on the zone's edge (the
    Karush-Kuhn-Tucker multipliers)."""
    m = len(dc)
    g_f = np.column_stack([(a + b) / 2 for a, b in grad]) * width
    g_c = np.stack([np.column_stack([(a + b) / 2 for a, b in dc[j]]) * width for j in range(m)], axis=1)
    near = np.abs(at_centre) <= np.abs(g_c).sum(2)  # twice the clearance's linear change over the box
    gram, rhs = np.einsum("nik,njk->nij", g_c, g_c), np.einsum("nik,nk->ni", g_c, g_f)
    eye = np.eye(m)
    ridge = 1e-9 * (np.trace(gram, axis1=1, axis2=2) + 1e-300)[:, None, None] * eye  # two links may share a point
    lam = np.zeros_like(at_centre)
    for _ in range(3):
        pair = near[:, :, None] & near[:, None, :]
        system = np.where(pair, gram, 0.0) + np.where(near, 0.0, 1.0)[:, :, None] * eye + ridge
        lam = np.linalg.solve(system, np.where(near, rhs, 0.0)[..., None])[..., 0]
        near &= lam >= 0
    return np.where(near & np.isfinite(lam), np.maximum(lam, 0.0), 0.0)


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


def wrap_refutes(scenario: Scenario, start, n_steps: int, budget: int,
                 windows: tuple[int, ...] = WINDOWS) -> tuple[bool, int]:
    """Whether no path of at most ``n_steps`` steps from ``start`` reaches the neighbourhood, proven by a
    window of one of the sizes ``windows`` (links) round one of the zones (module docstring), and the boxes
    examined (at most about ``budget``, all windows together). Each size alone first, then, where it cannot
    show it, with the path's first link from the start heading (the scenario's rule at ``start``)."""
    used = 0
    heading = initial_heading(scenario, np.asarray(start, dtype=float))
    for m in windows:
        for zone in scenario.zones:
            for lead in (None, heading):  # with the first link too where the window alone cannot show it
                w = _window(scenario, start, zone, n_steps, m, lead)
                if w is None or used >= budget:
                    break
                proven, k = _search(w, budget - used)
                used += k
                if proven or proven is None:  # proven, or out of budget
                    return bool(proven), used
    return False, used
