"""PS's initial guesses where zones move or appear: grid paths (:mod:`nogo.planners.ps.grid_guess`) round the
zones frozen where the vehicle would meet them. A local optimiser keeps its guess's side of every zone, so the
guesses differ in their sides, and each is solved (the fastest verified kept)."""

from __future__ import annotations

import numpy as np

from nogo.motion import segment_times
from nogo.planners.ps.grid_guess import grid_path
from nogo.scenario import Scenario, replace_unchecked
from nogo.zone import Zone

ROUNDS = 2
"""Times a guess is re-timed and its zones frozen again at the new meeting times."""


def moving_guesses(scenario: Scenario) -> list[np.ndarray]:
    """Distinct polylines from start to goal: the grid path round the zones where they are at time 0, round
    the zones that stand still only, and round every zone frozen where it is when a vehicle at constant speed
    along the straight line (then along the last guess) comes closest to it."""
    static = [z for z in scenario.zones if not z.dynamic]
    candidates = [_grid(scenario, [Zone(z.center, z.radius) for z in scenario.zones if z.appears_at == 0.0]),
                  _grid(scenario, static)]
    path = np.array([scenario.start, scenario.goal], dtype=float)
    for _ in range(ROUNDS):
        path = _grid(scenario, frozen_where_met(scenario, path))
        candidates.append(path)
        if path is None:
            break
    out: list[np.ndarray] = []
    for c in candidates:
        if c is not None and not any(len(c) == len(o) and np.allclose(c, o) for o in out):
            out.append(c)
    return out


def frozen_where_met(scenario: Scenario, path: np.ndarray) -> list[Zone]:
    """Each zone as a static one where it is when a vehicle at the scenario's speed along ``path`` comes
    closest to it (a zone that appears only after that, where it appears)."""
    pts = np.asarray(path, dtype=float)
    t = segment_times(pts, scenario.speed)
    fine = np.linspace(0.0, t[-1], max(2, int(t[-1] / scenario.dt * 8) + 1))
    where = np.column_stack([np.interp(fine, t, pts[:, 0]), np.interp(fine, t, pts[:, 1])])
    out = []
    for z in scenario.zones:
        if not z.dynamic:
            out.append(z)
            continue
        centres = np.asarray(z.center) + fine[:, None] * np.asarray(z.velocity)
        dist = np.linalg.norm(where - centres, axis=1)
        dist[fine < z.appears_at] = np.inf
        k = int(np.argmin(dist)) if np.isfinite(dist).any() else -1
        at = fine[k] if k >= 0 else z.appears_at
        out.append(Zone(z.center_at(at), z.radius))
    return out


def _grid(scenario: Scenario, zones: list[Zone]) -> np.ndarray | None:
    """The grid path round ``zones`` (the straight line where there are none)."""
    if not zones:
        return np.array([scenario.start, scenario.goal], dtype=float)
    return grid_path(replace_unchecked(scenario, zones=tuple(zones)))
