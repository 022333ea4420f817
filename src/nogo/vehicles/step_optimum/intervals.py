"""Interval arithmetic on arrays, and the shortest length round one disc at the origin with its gradient enclosed:
the pieces of the wrap bound (:mod:`nogo.vehicles.step_optimum.wrap_bound`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nogo.geometry import segment_point_distance
from nogo.shortest.oracle import round_length

TWO_PI = 2 * math.pi
ORIGIN = np.zeros((1, 2))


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
