"""How the vehicles follow a path planner's plan: each control period the step vehicle heads for the plan's
point one step ahead of it (a chord of the plan where its turn limit allows); the turn-limited vehicle makes
the same heading change evenly over the period's arc, within its turn radius."""

from __future__ import annotations

import math

import numpy as np

from nogo.geometry import wrap_angle
from nogo.scenario import Scenario

ARC_POINTS = 32
"""Points a turn-limited vehicle's arc of one period is judged at (chords 1/32 of a step: sag under 0.01)."""


def lookahead(path: np.ndarray, position: np.ndarray, distance: float) -> np.ndarray:
    """The point of ``path`` at ``distance`` from ``position``, ahead of the path's point nearest to it (the
    path's end where the rest of the path stays nearer)."""
    pts = np.asarray(path, dtype=float)
    if len(pts) < 2:
        return pts[-1]
    k, start = nearest_segment(pts, position)
    ahead = np.vstack([start, pts[k + 1:]])
    far = np.flatnonzero(np.linalg.norm(ahead - position, axis=1) >= distance)
    if len(far) == 0:
        return ahead[-1]
    j = int(far[0])
    if j == 0:
        return ahead[0]
    p, q = ahead[j - 1], ahead[j]  # the circle of ``distance`` round position crosses p -> q
    u, w = q - p, p - position
    aa, bb, cc = u @ u, 2 * u @ w, w @ w - distance**2
    tt = (-bb + math.sqrt(max(bb * bb - 4 * aa * cc, 0.0))) / (2 * aa)
    return p + min(max(tt, 0.0), 1.0) * u


def nearest_segment(path: np.ndarray, position: np.ndarray) -> tuple[int, np.ndarray]:
    """The segment of ``path`` (n >= 2 points) nearest to ``position`` and the point of it nearest."""
    a, b = path[:-1], path[1:]
    d = b - a
    s = np.clip(((position - a) * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-300), 0.0, 1.0)
    k = int(np.argmin(np.linalg.norm(a + s[:, None] * d - position, axis=1)))
    return k, a[k] + s[k] * d[k]


def remainder(path: np.ndarray, position: np.ndarray) -> np.ndarray:
    """The rest of ``path`` from ``position``: the position, then the path past its nearest segment's start."""
    pts = np.asarray(path, dtype=float)
    if len(pts) < 2:
        return np.vstack([position, pts[-1:]])
    k, _ = nearest_segment(pts, position)
    return np.vstack([position, pts[k + 1:]])


def step_action(scenario: Scenario, path: np.ndarray, position: np.ndarray, heading: float) -> float:
    """The step vehicle's heading change towards the plan's point one step ahead, within its turn limit."""
    target = lookahead(path, position, scenario.step_length)
    want = math.atan2(target[1] - position[1], target[0] - position[0])
    return float(np.clip(wrap_angle(want - heading), -scenario.max_turn, scenario.max_turn))


def arc(scenario: Scenario, position: np.ndarray, heading: float, curvature: float, length: float):
    """The points (ARC_POINTS, 2) and end heading of an arc of ``curvature`` and ``length`` from a pose."""
    s = np.linspace(0.0, length, ARC_POINTS + 1)[1:]
    if abs(curvature) < 1e-12:
        pts = position + s[:, None] * np.array([math.cos(heading), math.sin(heading)])
        return pts, heading
    phi = heading + curvature * s
    pts = position + np.column_stack([np.sin(phi) - math.sin(heading), math.cos(heading) - np.cos(phi)]) / curvature
    return pts, float(wrap_angle(heading + curvature * length))


def follow_curvature(scenario: Scenario, path: np.ndarray, position: np.ndarray, heading: float,
                     turn_radius: float) -> float:
    """The turn-limited vehicle's curvature over one period: the heading change the step vehicle would make
    towards the plan's point one step ahead (:func:`step_action`), made evenly over the period's arc, within
    1 / turn_radius. The arc ends heading where the chord to that point does, so it does not overshoot the
    plan as pure pursuit's arc through the point would (ending turned twice as far)."""
    change = math.atan2(*(lookahead(path, position, scenario.step_length) - position)[::-1]) - heading
    return float(np.clip(wrap_angle(change) / scenario.step_length, -1.0 / turn_radius, 1.0 / turn_radius))
