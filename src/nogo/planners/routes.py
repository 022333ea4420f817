"""Routes: exact paths as straight legs and circular arcs, their geometry and their sampling into polylines."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, first_disc_entry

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
    centers = np.array([z.center for z in zones])
    radii = np.array([z.radius for z in zones]) - ZONE_TOLERANCE
    return ~np.isfinite(first_disc_entry(p0, p1, centers, radii)).any(axis=1)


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
