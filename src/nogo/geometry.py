"""Vectorised segment geometry: where a straight segment first enters a disc or leaves the bounds.

A segment is p(t) = p0 + t (p1 - p0), t in [0, 1]. Every function takes arrays of N segments (shape (N, 2))
and M discs and answers for all pairs at once, so one call judges a whole batch of rollouts.
"""

from __future__ import annotations

import numpy as np

ZONE_TOLERANCE = 1e-6
"""A path may come this much closer to a zone's centre than its radius (length units) and still count as
outside: it absorbs the rounding of tangent points computed in floating point, nothing more."""


def first_disc_entry(p0: np.ndarray, p1: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                     inclusive: bool | np.ndarray = False) -> np.ndarray:
    """First t in [0, 1] at which each segment is inside each disc, shape (N, M); inf where never.

    ``inclusive=False`` tests the open disc (touching the circle is not entering it); ``inclusive=True`` the
    closed disc (touching counts, as for reaching the goal); an array of M booleans picks per disc. Whether a
    segment enters is decided on its closest approach to the centre, computed as a vector and measured with
    ``hypot`` (error about 1e-16 times the coordinates, not their squares, and no overflow); the entry point
    then follows from the half chord. Written with few array operations: a rollout judges a few dozen
    segments at a time, where each operation's overhead, not its arithmetic, is the cost.
    """
    p0, p1 = _segments(p0), _segments(p1)
    centers = np.atleast_2d(np.asarray(centers, dtype=float))
    radii = np.atleast_1d(np.asarray(radii, dtype=float))
    # x <= r exactly when x < nextafter(r, inf): the closed disc's test as the open one's
    limit = np.where(inclusive, np.nextafter(radii, np.inf), radii) if inclusive is not False else radii
    d = p1 - p0
    dx, dy = d[:, :1], d[:, 1:]
    wx, wy = p0[:, :1] - centers[:, 0], p0[:, 1:] - centers[:, 1]
    a = dx * dx + dy * dy
    moving = a > 0
    neg_a = np.where(moving, -a, -1.0)
    with np.errstate(invalid="ignore", over="ignore"):
        # the closest point of the line (0 for a point: its dx = dy = 0; signed zeros and a nan from infinite
        # coordinates change no answer below)
        t_line = (dx * wx + dy * wy) / neg_a
        t_seg = np.minimum(np.maximum(t_line, 0.0), 1.0)
        closest = np.hypot(wx + t_seg * dx, wy + t_seg * dy)
        off_line = np.hypot(wx + t_line * dx, wy + t_line * dy)
        half = np.sqrt(np.maximum((radii - off_line) * (radii + off_line), 0.0) / -neg_a)
    t1 = np.minimum(np.maximum(t_line - half, 0.0), 1.0)
    return np.where(np.hypot(wx, wy) < limit, 0.0, np.where((closest < limit) & moving, t1, np.inf))


def first_bounds_exit(p0: np.ndarray, p1: np.ndarray, bounds) -> np.ndarray:
    """First t in [0, 1] at which each segment leaves the closed box ``bounds``, shape (N,); inf where never."""
    p0, p1 = _segments(p0), _segments(p1)
    lo = np.array([bounds[0][0], bounds[1][0]], dtype=float)
    hi = np.array([bounds[0][1], bounds[1][1]], dtype=float)
    beyond = (p1 < lo) | (p1 > hi)
    t = np.full(len(p0), np.inf)
    rows = np.flatnonzero(beyond[:, 0] | beyond[:, 1])  # only a segment that ends outside can leave
    if len(rows):
        q0, q1 = p0[rows], p1[rows]
        d = q1 - q0
        safe = np.where(d != 0, d, 1.0)  # where d = 0 the segment cannot cross that side: never used
        side = np.minimum(np.where(q1 < lo, (lo - q0) / safe, np.inf), np.where(q1 > hi, (hi - q0) / safe, np.inf))
        t[rows] = np.maximum(np.minimum(side[:, 0], side[:, 1]), 0.0)
    outside0 = (p0 < lo) | (p0 > hi)
    t[outside0[:, 0] | outside0[:, 1]] = 0.0
    return t


def _segments(p) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    return p if p.ndim == 2 else np.atleast_2d(p)


def segment_point_distance(p0: np.ndarray, p1: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Smallest distance from each segment to each point, shape (N, M)."""
    return segment_point_closest(p0, p1, points)[0]


def segment_point_closest(p0: np.ndarray, p1: np.ndarray, points: np.ndarray) -> tuple:
    """Closest approach of each segment p0 -> p1 (N) to each point (M): the distances (N, M), the clipped
    parameters t of the closest points p0 + t (p1 - p0) (N, M), and the unit vectors from each point to its
    closest point (N, M, 2; zero where they coincide). The distance moves by ((1 - t) dp0 + t dp1) . unit
    when the ends move (the envelope theorem, also where t is clipped)."""
    p0 = np.atleast_2d(np.asarray(p0, dtype=float))[:, None, :]
    p1 = np.atleast_2d(np.asarray(p1, dtype=float))[:, None, :]
    q = np.atleast_2d(np.asarray(points, dtype=float))[None, :, :]
    d = p1 - p0
    dd = np.einsum("nmk,nmk->nm", d, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dd > 0, np.einsum("nmk,nmk->nm", q - p0, d) / dd, 0.0)
    t = np.clip(t, 0.0, 1.0)
    gap = p0 + t[..., None] * d - q
    dist = np.linalg.norm(gap, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = np.where(dist[..., None] > 0, gap / dist[..., None], 0.0)
    return dist, t, unit


def max_penetration(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> float:
    """Deepest entry of a polyline into any disc, radius minus closest approach (<= 0 when it stays outside)."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        dist = np.linalg.norm(points[:, None, :] - np.asarray(centers)[None], axis=-1)
    else:
        dist = segment_point_distance(points[:-1], points[1:], centers)
    return float((np.asarray(radii)[None, :] - dist).max())


def polyline_length(points: np.ndarray) -> float:
    """Sum of the segment lengths of a polyline."""
    points = np.asarray(points, dtype=float)
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) > 1 else 0.0


def winding_angles(points: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """The angle a polyline turns round each centre: the sum over its segments of the signed angle each
    subtends there (each in (-pi, pi]; exact for a polyline whose segments miss the centre). Two paths
    between the same ends pass a disc round a centre on the same side when their angles differ by less than
    pi (they differ by a multiple of 2 pi, up to how far apart their ends are)."""
    w = np.asarray(points, dtype=float)[:, None, :] - np.asarray(centers, dtype=float).reshape(-1, 2)[None]
    return subtended_angles(w[:-1], w[1:]).sum(axis=0)


def subtended_angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The signed angle from each vector a to b (..., 2), in (-pi, pi]: what a segment subtends at a centre,
    given its ends relative to it."""
    return np.arctan2(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0], (a * b).sum(axis=-1))


def shortcut_polyline(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """A polyline clear of the open discs, shortened without changing how it winds round them: the shortest
    path through a subsequence of its vertices (both ends kept) whose every segment, from vertex i to vertex j,
    is clear of every disc (touching allowed, as :func:`first_disc_entry` with ``inclusive=False``) and winds
    round every centre as the vertices i..j it skips do (their winding angles differ by a multiple of 2 pi;
    less than pi apart means equal, so the loop they make winds round no centre). So the result is clear, no
    longer than the polyline, and passes every disc on the side it does. A dynamic programme over the n^2
    vertex pairs (each segment (i, i + 1) is the polyline's own). Meant for a polyline that is itself clear."""
    p = np.asarray(points, dtype=float)
    c, r = np.asarray(centers, dtype=float), np.asarray(radii, dtype=float)
    n = len(p)
    if n < 3:
        return p.copy()
    w = p[:, None, :] - c[None]  # (n, m, 2)
    cum = np.vstack([np.zeros(len(c)), np.cumsum(subtended_angles(w[:-1], w[1:]), axis=0)])  # from vertex 0
    i, j = np.triu_indices(n, 1)  # every pair of vertices, i < j, in one test
    clear = ~np.isfinite(first_disc_entry(p[i], p[j], c, r)).any(axis=1)
    same = (np.abs(cum[j] - cum[i] - subtended_angles(w[i], w[j])) < np.pi).all(axis=1)
    ok = (clear & same) | (j == i + 1)  # or its own segment
    length = np.hypot(*(p[j] - p[i]).T)
    best = np.full(n, np.inf)
    best[0] = 0.0
    before = np.zeros(n, dtype=int)
    row = 0
    for v in range(n - 1):  # the pairs from vertex v: best[v] is final, every edge into it relaxed before
        k = slice(row, row + n - 1 - v)
        row = k.stop
        via = np.where(ok[k], best[v] + length[k], np.inf)
        better = via < best[v + 1:]
        best[v + 1:][better], before[v + 1:][better] = via[better], v
    keep = [n - 1]
    while keep[-1] != 0:
        keep.append(int(before[keep[-1]]))
    return p[keep[::-1]]


def wrap_angle(phi):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(phi) + np.pi) % (2 * np.pi) - np.pi


def onto_disc(point, center, r: float, slack: float = 1e-6) -> np.ndarray:
    """A path's last point, on the edge of the closed disc up to rounding (or a solver's tolerance), moved a
    hair inside it: by at most ``slack`` r; a point farther out is returned as it is, for the judge to fail."""
    p, c = np.asarray(point, dtype=float), np.asarray(center, dtype=float)
    d = float(np.hypot(*(p - c)))
    target = r * (1 - 1e-12)
    return p if d <= target or d > r * (1 + slack) else c + (p - c) * (target / d)
