"""A frame of an episode as an RGB array (``render_mode="rgb_array"``): the bounds, the zones, the goal's
neighbourhood and the path so far, drawn with numpy alone (no plotting library, fast enough to record every
step)."""

from __future__ import annotations

import numpy as np

from nogo.scenario import Scenario

BACKGROUND, ZONE, GOAL, PATH, VEHICLE = (245, 245, 240), (200, 60, 50), (60, 160, 80), (40, 70, 160), (0, 0, 0)


def frame(scenario: Scenario, points: np.ndarray, size: int = 256) -> np.ndarray:
    """(size, size, 3) uint8: the scenario's bounds filled, zones red, the goal's neighbourhood green, the path
    (points (n, 2)) blue, its last point black; y up."""
    (x0, x1), (y0, y1) = scenario.bounds
    scale = (size - 1) / max(x1 - x0, y1 - y0)
    cols, rows = np.meshgrid(np.arange(size), np.arange(size))
    wx, wy = x0 + cols / scale, y0 + (size - 1 - rows) / scale  # the world point at each pixel's centre
    img = np.empty((size, size, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    for z in scenario.zones:
        img[np.hypot(wx - z.center[0], wy - z.center[1]) < z.radius] = ZONE
    img[np.hypot(wx - scenario.goal[0], wy - scenario.goal[1]) <= scenario.goal_radius] = GOAL
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) > 1:
        t = np.linspace(0.0, 1.0, 64)[:, None, None]
        along = (pts[:-1] + t * (pts[1:] - pts[:-1])).reshape(-1, 2)
        _dots(img, along, scale, x0, y0, size, PATH, 1)
    if len(pts):
        _dots(img, pts[-1:], scale, x0, y0, size, VEHICLE, 3)
    return img


def _dots(img, pts, scale, x0, y0, size, colour, radius: int) -> None:
    c = np.round((pts[:, 0] - x0) * scale).astype(int)
    r = size - 1 - np.round((pts[:, 1] - y0) * scale).astype(int)
    for dr in range(-radius + 1, radius):
        for dc in range(-radius + 1, radius):
            rr, cc = r + dr, c + dc
            keep = (rr >= 0) & (rr < size) & (cc >= 0) & (cc < size)
            img[rr[keep], cc[keep]] = colour
