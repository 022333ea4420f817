"""The judge's test of segments against zones that move and appear (:class:`nogo.scenario.Zone`'s
``velocity`` and ``appears_at``), exact: over a segment travelled from time t0 to t1 at constant velocity, the
vehicle's position relative to a zone moving at constant velocity is itself a straight segment, so the static
segment-disc test (:func:`nogo.geometry.disc_entry_t`) decides it against a disc at the origin. A zone that
appears during the segment is tested on the part after it appears; one that appears on the vehicle is entered
at that instant."""

from __future__ import annotations

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, disc_entry_t


def moving_disc_entry_t(p0: np.ndarray, p1: np.ndarray, t0: np.ndarray, t1: np.ndarray, center, velocity,
                        radius: float, appears_at: float = 0.0) -> np.ndarray:
    """For N segments p0 -> p1 travelled from times t0 to t1 (arrays (N, 2), (N,)), the first fraction s in
    [0, 1] at which each comes closer than ``radius - ZONE_TOLERANCE`` to the zone's centre ``center +
    velocity t`` while the zone exists (t >= ``appears_at``); inf where never."""
    p0, p1 = np.atleast_2d(np.asarray(p0, dtype=float)), np.atleast_2d(np.asarray(p1, dtype=float))
    t0, t1 = np.asarray(t0, dtype=float).reshape(-1), np.asarray(t1, dtype=float).reshape(-1)
    c, v = np.asarray(center, dtype=float), np.asarray(velocity, dtype=float)
    span = t1 - t0
    begin = np.clip(np.where(span > 0, (appears_at - t0) / np.where(span > 0, span, 1.0), 0.0), 0.0, 1.0)
    begin = np.where(t0 >= appears_at, 0.0, begin)
    exists = t1 >= appears_at
    q0 = p0 + begin[:, None] * (p1 - p0) - (c + v * (t0 + begin * span)[:, None])  # where the part starts
    q1 = p1 - (c + v * t1[:, None])
    r = radius - ZONE_TOLERANCE  # the open disc the static judge tests a zone as
    u = disc_entry_t(q0[:, 0], q0[:, 1], q1[:, 0], q1[:, 1], 0.0, 0.0, r, r)
    hit = exists & np.isfinite(u)
    return np.where(hit, begin + np.where(hit, u, 0.0) * (1.0 - begin), np.inf)


def segment_times(points: np.ndarray, speed: float, times: np.ndarray | None = None) -> np.ndarray:
    """The time at each point of a path: ``times`` where they are given (n finite, non-decreasing times from
    0), else its arc length over ``speed`` (a vehicle at constant speed from time 0)."""
    pts = np.asarray(points, dtype=float)
    if times is not None:
        t = np.asarray(times, dtype=float).reshape(-1)
        if len(t) == len(pts) and np.isfinite(t).all() and (np.diff(t) >= 0).all():
            return t - t[0]
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))]) / speed


def edge_distances(zones, points: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Each point's distance (n, m) to the edge of each zone where that zone is at the point's time (negative:
    inside); inf where the zone does not exist yet."""
    pts, t = np.asarray(points, dtype=float).reshape(-1, 2), np.asarray(times, dtype=float).reshape(-1)
    c = np.array([z.center for z in zones], dtype=float).reshape(-1, 2)
    v = np.array([z.velocity for z in zones], dtype=float).reshape(-1, 2)
    r = np.array([z.radius for z in zones], dtype=float)
    a = np.array([z.appears_at for z in zones], dtype=float)
    where = c[None] + t[:, None, None] * v[None]
    d = np.linalg.norm(pts[:, None] - where, axis=-1) - r
    return np.where(t[:, None] >= a[None], d, np.inf)
