"""Routes: exact paths as straight legs and circular arcs, their geometry and their sampling into polylines."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, segments_clear

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Leg:
    """A straight leg (``zone = -1``) from ``a`` to ``b``, or an arc on ``zone`` from angle ``a`` turning ``b``
    radians (positive counter-clockwise)."""

    zone: int
    start: tuple[float, float]
    a: float | tuple[float, float]
    b: float | tuple[float, float]
    length: float


@dataclass(frozen=True)
class Route:
    """An exact shortest path: its legs, its exact length and the scenario's zones."""

    legs: tuple[Leg, ...]
    length: float
    zones: tuple


def tangent_angle(p, c, r: float, side: float) -> float:
    """Angle (from the centre) of the tangent point of ``p`` on the circle; side +1 / -1 picks which."""
    base = math.atan2(p[1] - c[1], p[0] - c[0])
    return base + side * math.acos(r / math.dist(p, c))


def directed_tangent(c1, r1: float, o1: float, c2, r2: float, o2: float):
    """The directed tangent leaving circle (c1, r1) in direction o1 and arriving on (c2, r2) in direction o2:
    (leave point, arrive point, length), or None."""
    wx, wy = c2[0] - c1[0], c2[1] - c1[1]
    d = math.hypot(wx, wy)
    k = o2 * r2 - o1 * r1
    if d == 0 or abs(k) > d:
        return None
    theta = math.atan2(wy, wx) - math.asin(k / d)
    nx, ny = -math.sin(theta), math.cos(theta)
    p1 = (c1[0] - o1 * r1 * nx, c1[1] - o1 * r1 * ny)
    p2 = (c2[0] - o2 * r2 * nx, c2[1] - o2 * r2 * ny)
    return p1, p2, math.sqrt(max(d * d - k * k, 0.0))


def on_circle(z, angle: float) -> tuple[float, float]:
    return (z.center[0] + z.radius * math.cos(angle), z.center[1] + z.radius * math.sin(angle))


def chord_clear(p, q, c, r: float) -> bool:
    """Scalar form of the open-disc test of :func:`nogo.geometry.first_disc_entry` for one segment: clear
    when its closest approach to the centre is at least ``r``."""
    dx, dy, wx, wy = q[0] - p[0], q[1] - p[1], p[0] - c[0], p[1] - c[1]
    a = dx * dx + dy * dy
    t = 0.0 if a == 0 else min(max(-(dx * wx + dy * wy) / a, 0.0), 1.0)
    return math.hypot(wx + t * dx, wy + t * dy) >= r


def segment_clear(zones, p0, p1) -> np.ndarray:
    centers = np.array([z.center for z in zones], dtype=float).reshape(-1, 2)
    radii = np.array([z.radius for z in zones]) - ZONE_TOLERANCE
    return segments_clear(p0, p1, centers, radii)


def route_states(route: Route, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, unit tangent and curvature vector (towards the centre on arcs, 0 on straight legs) at the
    arc lengths ``s`` along a route, each of shape (len(s), 2)."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, route.length)
    pos, tan, curv = np.zeros((len(s), 2)), np.zeros((len(s), 2)), np.zeros((len(s), 2))
    ends = np.cumsum([leg.length for leg in route.legs])
    leg_of = np.minimum(np.searchsorted(ends, s, side="left"), len(route.legs) - 1)
    begins = ends - [leg.length for leg in route.legs]
    for k, leg in enumerate(route.legs):
        sel = leg_of == k
        ds = s[sel] - begins[k]
        if leg.zone < 0:
            a, b = np.asarray(leg.a), np.asarray(leg.b)
            u = (b - a) / leg.length if leg.length > 0 else np.zeros(2)
            pos[sel] = a + ds[:, None] * u
            tan[sel] = u
            continue
        z = route.zones[leg.zone]
        sign = 1.0 if leg.b >= 0 else -1.0
        ang = leg.a + sign * ds / z.radius
        radial = np.column_stack([np.cos(ang), np.sin(ang)])
        pos[sel] = np.asarray(z.center) + z.radius * radial
        tan[sel] = sign * np.column_stack([-np.sin(ang), np.cos(ang)])
        curv[sel] = -radial / z.radius
    return pos, tan, curv


def sample_route(route: Route, speed: float, arc_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points and times along a route; each arc becomes its circumscribed polygon (edges tangent to the
    circle, corners at the angles (k - 1/2) * step), each point timed where the true path passes it."""
    pts, times, s = [np.array([route.legs[0].start])], [np.zeros(1)], 0.0
    for leg in route.legs:
        if leg.zone >= 0:
            z = route.zones[leg.zone]
            m = max(1, math.ceil(abs(leg.b) / arc_step))
            step = leg.b / m
            k = np.arange(m) + 0.5
            a = leg.a + k * step
            reach = z.radius / math.cos(step / 2)
            pts.append(np.column_stack([z.center[0] + reach * np.cos(a), z.center[1] + reach * np.sin(a)]))
            times.append((s + z.radius * abs(step) * k) / speed)
            end = on_circle(z, leg.a + leg.b)
        else:
            end = leg.b
        s += leg.length
        pts.append(np.array([end]))
        times.append(np.array([s / speed]))
    return np.concatenate(pts), np.concatenate(times)


def angle_of(p, c) -> float:
    """Angle of the point p seen from the centre c."""
    return math.atan2(p[1] - c[1], p[0] - c[0])


def sweep_angle(a_from: float, a_to: float, sense: float) -> float:
    """Angle in [0, 2 pi) turned from a_from to a_to in direction ``sense`` (+1 counter-clockwise)."""
    s = (sense * (a_to - a_from)) % TWO_PI
    return 0.0 if s > TWO_PI - 1e-12 else s


def cut_route(route: Route, goal, r: float) -> Route | None:
    """The route up to where it first enters the closed disc of radius r round ``goal`` (None if never): a
    route to the goal's neighbourhood."""
    legs, total = [], 0.0
    for leg in route.legs:
        if leg.zone < 0:
            s = segment_entry(leg.a, leg.b, goal, r)
            if s is not None:
                f = s / leg.length if leg.length else 0.0
                end = (leg.a[0] + (leg.b[0] - leg.a[0]) * f, leg.a[1] + (leg.b[1] - leg.a[1]) * f)
                return compact(Route((*legs, Leg(-1, leg.a, leg.a, end, s)), total + s, route.zones))
        else:
            c = route.zones[leg.zone]
            sense = 1.0 if leg.b >= 0 else -1.0
            s = first_arc_entry(c.center, c.radius, leg.a, sense, goal, r)
            if s is not None and s <= abs(leg.b):
                return compact(Route((*legs, Leg(leg.zone, leg.start, leg.a, sense * s, c.radius * s)),
                                     total + c.radius * s, route.zones))
        legs.append(leg)
        total += leg.length
    return None


def compact(route: Route) -> Route:
    """The route without its legs of no length (a cut or a tangency can leave one), its first leg kept if
    all are."""
    legs = tuple(leg for leg in route.legs if leg.length > 0)
    return Route(legs or route.legs[:1], route.length, route.zones)


def segment_entry(a, b, goal, r: float) -> float | None:
    """Distance along the segment a -> b at which it first comes within r of the goal."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dx, dy)
    if math.dist(a, goal) <= r:
        return 0.0
    if length == 0:
        return None
    ux, uy = dx / length, dy / length
    wx, wy = goal[0] - a[0], goal[1] - a[1]
    along = wx * ux + wy * uy
    off2 = (wx * wx + wy * wy) - along * along
    if off2 > r * r:
        return None
    s = along - math.sqrt(max(r * r - off2, 0.0))
    return s if 0.0 <= s <= length else None


def first_arc_entry(c, rho: float, a0: float, sense: float, goal, r: float) -> float | None:
    """Angle turned from a0 (in direction ``sense``) until the circle first comes within r of the goal."""
    if math.dist((c[0] + rho * math.cos(a0), c[1] + rho * math.sin(a0)), goal) <= r:
        return 0.0
    d = math.dist(c, goal)
    if d > rho + r or d + r < rho or d == 0:
        return None  # the circle never meets the disc (or the disc lies inside it)
    half = math.acos(max(-1.0, min(1.0, (d * d + rho * rho - r * r) / (2 * d * rho))))
    toward = angle_of(goal, c)
    return min(sweep_angle(a0, toward - half, sense), sweep_angle(a0, toward + half, sense))


