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
    closed disc (touching counts, as for reaching the goal); an array of M booleans picks per disc. The test
    is :func:`disc_entry_t`, on every pair at once.
    """
    p0, p1 = _segments(p0), _segments(p1)
    centers = np.atleast_2d(np.asarray(centers, dtype=float))
    radii = np.atleast_1d(np.asarray(radii, dtype=float))
    with np.errstate(invalid="ignore", over="ignore"):
        return disc_entry_t(p0[:, :1], p0[:, 1:], p1[:, :1], p1[:, 1:], centers[:, 0], centers[:, 1], radii,
                            disc_limits(radii, inclusive))


CLEAR_CHUNK = 4096
"""Segments :func:`segments_clear` tests at a time: its memory grows with this times the discs, not with all."""


COMPILED_FROM = 1 << 27
"""From this many (segment, disc) pairs on, :func:`segments_clear` runs compiled where numba is installed (its
loop stops at a segment's first disc; numpy's form asks every pair whose boxes meet)."""


def _compiled_segments_clear():
    try:
        from nogo.kernels import segments_clear_each  # heavy and optional (numba): only for big batches
    except ImportError:
        return None
    return segments_clear_each


def segments_clear(p0: np.ndarray, p1: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Which segments enter no open disc, shape (N,): :func:`first_disc_entry`'s test, asked only of the
    (segment, disc) pairs whose bounding boxes meet (a segment can enter no other disc), a chunk of segments at
    a time, so that many discs and many segments need neither the time nor the memory of every pair."""
    p0, p1 = _segments(p0), _segments(p1)
    centers = np.atleast_2d(np.asarray(centers, dtype=float)).reshape(-1, 2)
    radii = np.atleast_1d(np.asarray(radii, dtype=float))
    if len(p0) * len(radii) > COMPILED_FROM and (compiled := _compiled_segments_clear()) is not None:
        return compiled(np.ascontiguousarray(p0), np.ascontiguousarray(p1), np.ascontiguousarray(centers),
                        np.ascontiguousarray(radii))
    clear = np.ones(len(p0), dtype=bool)
    lo, hi = np.minimum(p0, p1), np.maximum(p0, p1)
    c_lo, c_hi = centers - radii[:, None], centers + radii[:, None]
    for s in range(0, len(p0), CLEAR_CHUNK):
        k = slice(s, s + CLEAR_CHUNK)
        near = ((lo[k, None, 0] <= c_hi[None, :, 0]) & (hi[k, None, 0] >= c_lo[None, :, 0])
                & (lo[k, None, 1] <= c_hi[None, :, 1]) & (hi[k, None, 1] >= c_lo[None, :, 1]))
        i, j = np.nonzero(near)
        if len(i) == 0:
            continue
        a, b = p0[k][i], p1[k][i]
        with np.errstate(invalid="ignore", over="ignore"):
            t = disc_entry_t(a[:, 0], a[:, 1], b[:, 0], b[:, 1], centers[j, 0], centers[j, 1], radii[j], radii[j])
        clear[s + i[np.isfinite(t)]] = False
    return clear


def segments_clear_each(p0: np.ndarray, p1: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """:func:`segments_clear` a segment and a disc at a time, each segment stopping at the first disc it enters
    (the form :mod:`nogo.kernels` compiles; the same answers: the same box test, then :func:`disc_entry_t`)."""
    clear = np.ones(p0.shape[0], dtype=np.bool_)
    for i in range(p0.shape[0]):
        x0, y0, x1, y1 = p0[i, 0], p0[i, 1], p1[i, 0], p1[i, 1]
        lo_x, hi_x, lo_y, hi_y = min(x0, x1), max(x0, x1), min(y0, y1), max(y0, y1)
        for j in range(centers.shape[0]):
            cx, cy, r = centers[j, 0], centers[j, 1], radii[j]
            if lo_x <= cx + r and hi_x >= cx - r and lo_y <= cy + r and hi_y >= cy - r:
                if np.isfinite(disc_entry_t(x0, y0, x1, y1, cx, cy, r, r)):
                    clear[i] = False
                    break
    return clear


def points_free(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Which points lie in no open disc, shape (N,), a chunk of points at a time. Among many discs each point
    asks only those whose boxes cover its cell of a grid (:class:`DiscGrid`), so time and memory grow with
    the points times the discs near them, not with all the discs."""
    pts = np.atleast_2d(np.asarray(points, dtype=float)).reshape(-1, 2)
    centers = np.atleast_2d(np.asarray(centers, dtype=float)).reshape(-1, 2)
    radii = np.atleast_1d(np.asarray(radii, dtype=float))
    free = np.ones(len(pts), dtype=bool)
    grid = DiscGrid(centers, radii) if min(len(radii), len(pts)) > GRID_FROM else None
    for s in range(0, len(pts), CLEAR_CHUNK):
        chunk = pts[s:s + CLEAR_CHUNK]
        if grid is None:
            d = chunk[:, None, :] - centers[None]
            free[s:s + CLEAR_CHUNK] = ~(np.hypot(d[..., 0], d[..., 1]) < radii[None]).any(axis=1)
            continue
        i, j = grid.pairs(chunk)
        inside = np.hypot(chunk[i, 0] - centers[j, 0], chunk[i, 1] - centers[j, 1]) < radii[j]
        free[s + i[inside]] = False
    return free


GRID_FROM = 32
"""From this many discs and points on, :func:`points_free` asks a :class:`DiscGrid` which discs are near a
point (fewer: every pair is cheaper than the grid)."""


class DiscGrid:
    """A uniform grid over the discs' boxes, each cell listing the discs whose boxes meet it: a point of a cell
    can lie only in those (the cell is found with the same rounding as the discs' cells, so none is missed)."""

    def __init__(self, centers: np.ndarray, radii: np.ndarray):
        lo, hi = (centers - radii[:, None]).min(axis=0), (centers + radii[:, None]).max(axis=0)
        self.n = int(np.clip(np.sqrt(len(radii)), 1, 1024))
        self.lo, self.h = lo, max(float((hi - lo).max()) / self.n, 1e-300)
        c0 = self._cells(centers - radii[:, None])
        c1 = self._cells(centers + radii[:, None])
        wide, high = c1[:, 0] - c0[:, 0] + 1, c1[:, 1] - c0[:, 1] + 1
        count = wide * high
        disc = np.repeat(np.arange(len(radii)), count)
        k = np.arange(len(disc)) - np.repeat(np.cumsum(count) - count, count)
        keys = (c0[disc, 0] + k // high[disc]) * self.n + c0[disc, 1] + k % high[disc]
        order = np.argsort(keys, kind="stable")
        self.keys, self.discs = keys[order], disc[order]

    def _cells(self, points: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return np.clip(np.floor((points - self.lo) / self.h), 0, self.n - 1).astype(np.int64)

    def pairs(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, disc) index pairs to test: each point with the discs listed in its cell."""
        cell = self._cells(points)
        key = cell[:, 0] * self.n + cell[:, 1]
        first = np.searchsorted(self.keys, key, side="left")
        count = np.searchsorted(self.keys, key, side="right") - first
        i = np.repeat(np.arange(len(points)), count)
        offset = np.arange(len(i)) - np.repeat(np.cumsum(count) - count, count)
        return i, self.discs[np.repeat(first, count) + offset]


def disc_limits(radii: np.ndarray, inclusive: bool | np.ndarray = False) -> np.ndarray:
    """The bound :func:`disc_entry_t` compares distances with: an open disc's radius, and for a closed disc
    the next float above it (x <= r exactly when x < nextafter(r, inf): the closed disc's test as the open
    one's)."""
    return np.where(inclusive, np.nextafter(radii, np.inf), radii) if inclusive is not False else radii


def first_bounds_exit(p0: np.ndarray, p1: np.ndarray, bounds) -> np.ndarray:
    """First t in [0, 1] at which each segment leaves the closed box ``bounds``, shape (N,); inf where never.
    The test is :func:`bounds_exit_t`."""
    p0, p1 = _segments(p0), _segments(p1)
    lo, hi = box_corners(bounds)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        return bounds_exit_t(p0[:, 0], p0[:, 1], p1[:, 0], p1[:, 1], lo[0], lo[1], hi[0], hi[1])


def box_corners(bounds) -> tuple[np.ndarray, np.ndarray]:
    """((x0, x1), (y0, y1)) as the corners (x0, y0) and (x1, y1)."""
    return (np.array([bounds[0][0], bounds[1][0]], dtype=float),
            np.array([bounds[0][1], bounds[1][1]], dtype=float))


EVENT_CHUNK = 1 << 19
"""(segment, disc) pairs :func:`first_segment_events` computes at a time."""


def first_segment_events(p0: np.ndarray, p1: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                         limit: np.ndarray, n_zones: int, lo: np.ndarray, hi: np.ndarray) -> tuple:
    """Per segment p0 -> p1 (N, 2), the first of three events and where along it: entering one of the first
    ``n_zones`` discs (centres (M, 2), radii and :func:`disc_limits` (M,)): code 0; leaving the box of corners
    lo, hi: 1; entering the disc after them, where there is one: 2 (:func:`first_event`). Returns code (N,)
    int and t (N,); numpy, on a chunk of segments at a time (memory: the chunk times the discs).
    :func:`first_segment_events_each` is the same, a segment at a time, compiled."""
    zone, last = np.full(len(p0), np.inf), np.full(len(p0), np.inf)
    rows = max(1, EVENT_CHUNK // max(1, len(radii)))
    for s in range(0, len(p0), rows):
        a, b = p0[s:s + rows], p1[s:s + rows]
        with np.errstate(invalid="ignore", over="ignore"):
            t = disc_entry_t(a[:, :1], a[:, 1:], b[:, :1], b[:, 1:], centers[:, 0], centers[:, 1], radii, limit)
        if n_zones:
            zone[s:s + rows] = t[:, :n_zones].min(axis=1)
        if t.shape[1] > n_zones:
            last[s:s + rows] = t[:, n_zones]
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        box = bounds_exit_t(p0[:, 0], p0[:, 1], p1[:, 0], p1[:, 1], lo[0], lo[1], hi[0], hi[1])
    return first_event(zone, box, last)


def first_segment_events_each(p0: np.ndarray, p1: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                              limit: np.ndarray, n_zones: int, lo: np.ndarray, hi: np.ndarray) -> tuple:
    """:func:`first_segment_events` a segment and a disc at a time, in loops: the form :mod:`nogo.kernels`
    compiles (in plain Python slow, but the same answers)."""
    n = p0.shape[0]
    code, t = np.empty(n, dtype=np.int64), np.empty(n)
    for i in range(n):
        x0, y0, x1, y1 = p0[i, 0], p0[i, 1], p1[i, 0], p1[i, 1]
        zone, last = np.inf, np.inf
        for j in range(centers.shape[0]):
            tj = disc_entry_t(x0, y0, x1, y1, centers[j, 0], centers[j, 1], radii[j], limit[j])
            if j < n_zones:
                zone = np.minimum(zone, tj)
            else:
                last = tj
        box = bounds_exit_t(x0, y0, x1, y1, lo[0], lo[1], hi[0], hi[1])
        code[i], t[i] = first_event(zone, box, last)
    return code, t


# The judge's arithmetic, written once and elementwise: numpy runs it on arrays that broadcast (all segments
# and discs at once), numba compiles it on floats (nogo.kernels: a segment at a time, for one path). Hence
# only arithmetic, numpy ufuncs and `select` (np.where here; compiled, the conditional expression), and no
# errstate (the numpy callers set it).

def select(cond, a, b):
    """a where cond, else b, elementwise (np.where)."""
    return np.where(cond, a, b)


def disc_entry_t(x0, y0, x1, y1, cx, cy, radius, limit):
    """First t in [0, 1] at which the segment (x0, y0) -> (x1, y1) comes closer than ``limit`` to the centre
    (cx, cy) of a disc of ``radius``; inf where never. Whether it enters is decided on its closest approach to
    the centre, computed as a vector and measured with ``hypot`` (error about 1e-16 times the coordinates, not
    their squares, and no overflow); the entry point then follows from the half chord."""
    dx, dy = x1 - x0, y1 - y0
    wx, wy = x0 - cx, y0 - cy
    a = dx * dx + dy * dy
    moving = a > 0
    neg_a = select(moving, -a, -1.0)
    # the closest point of the line (0 for a point: its dx = dy = 0; signed zeros and a nan from infinite
    # coordinates change no answer below)
    t_line = (dx * wx + dy * wy) / neg_a
    t_seg = np.minimum(np.maximum(t_line, 0.0), 1.0)
    closest = np.hypot(wx + t_seg * dx, wy + t_seg * dy)
    off_line = np.hypot(wx + t_line * dx, wy + t_line * dy)
    half = np.sqrt(np.maximum((radius - off_line) * (radius + off_line), 0.0) / -neg_a)
    t1 = np.minimum(np.maximum(t_line - half, 0.0), 1.0)
    return select(np.hypot(wx, wy) < limit, 0.0, select((closest < limit) & moving, t1, np.inf))


def leaves_t(a0, a1, lo, hi):
    """First t at which one coordinate, a0 -> a1, crosses out of [lo, hi] on the side where it ends outside;
    inf where it ends inside."""
    d = a1 - a0
    safe = select(d != 0, d, 1.0)  # where d = 0 the coordinate cannot cross that side: never used
    return np.minimum(select(a1 < lo, (lo - a0) / safe, np.inf), select(a1 > hi, (hi - a0) / safe, np.inf))


def bounds_exit_t(x0, y0, x1, y1, x_lo, y_lo, x_hi, y_hi):
    """First t in [0, 1] at which the segment (x0, y0) -> (x1, y1) leaves the closed box [x_lo, x_hi] x
    [y_lo, y_hi]: 0 where it starts outside, inf where it never leaves."""
    t = np.maximum(np.minimum(leaves_t(x0, x1, x_lo, x_hi), leaves_t(y0, y1, y_lo, y_hi)), 0.0)
    return select((x0 < x_lo) | (x0 > x_hi) | (y0 < y_lo) | (y0 > y_hi), 0.0, t)


def first_event(zone_t, box_t, last_t):
    """The first of three events (a zone entered at ``zone_t``, the box left at ``box_t``, the last disc
    entered at ``last_t``): its code 0, 1 or 2, ties going to the lower code (a failure before reaching), and
    its t; code -1 where none happens (all inf), or where a t is nan (then t is nan)."""
    first = np.minimum(np.minimum(zone_t, box_t), last_t)
    code = select((zone_t <= box_t) & (zone_t <= last_t), 0, select(box_t <= last_t, 1, 2))
    return select(first < np.inf, code, -1), first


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
    d = points[1:] - points[:-1]
    return float(np.sqrt((d * d).sum(axis=1)).sum())  # np.linalg.norm's own sum, without its overhead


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
