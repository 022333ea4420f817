"""The checks between the nodes: the collocating polynomials against the zones, the bounds and the turn limit,
the returned polyline against the judge, and the refinement of the intervals that fail."""

from __future__ import annotations

import math

import numpy as np

from nogo.motion import edge_distances
from nogo.planners.ps.config import PSConfig
from nogo.planners.ps.lgl import interpolation_matrix, lgl_diff_matrix, lgl_nodes
from nogo.planners.ps.sampling import interval_polynomials, sample_solution
from nogo.planners.ps.solve import Solution
from nogo.planners.ps.transcription import interval_rows
from nogo.result import judge_paths
from nogo.scenario import Scenario
from nogo.shortest.visibility import in_box


def check_between_nodes(scenario: Scenario, sol: Solution, cfg: PSConfig) -> tuple[float, list[int]]:
    """Deepest entry of the continuous path into any zone (r - closest distance, length units; <= 0 when
    clear) and the intervals whose curve comes closer than r (1 + clearance) or leaves the bounds (the nodes
    keep to both; a curve that turns sharply between them, as a free vehicle's whose start heading is pinned
    towards a side of the bounds, may not)."""
    depth, bad = -math.inf, []
    box = _start_in_bounds(scenario)  # from a start outside them no refinement brings the path inside
    radii = np.array([z.radius for z in scenario.zones])
    for i, (times, pos) in enumerate(interval_polynomials(sol, cfg.n_nodes, cfg.dense)):
        edge = edge_distances(scenario.zones, pos, times).min(axis=0)  # each zone where it is at each time
        depth = max(depth, float((-edge).max()))
        if (edge < radii * cfg.clearance).any() and i not in bad:
            bad.append(i)
        if box and i not in bad and not in_box(pos, scenario.bounds).all():
            bad.append(i)
    return depth, bad


def _start_in_bounds(scenario: Scenario) -> bool:
    """Whether the start lies in the closed bounds (a map plans starts beyond them, which the judge then fails
    at the start whatever the path)."""
    return bool(in_box(np.array([scenario.start]), scenario.bounds)[0])


def judged_cut(scenario: Scenario, sol: Solution, cfg: PSConfig) -> tuple[list[int], tuple]:
    """The interval (as a list of one, or none) where the polyline the plan returns
    (:func:`sample_solution`, returned too) first enters a zone or leaves the bounds by the judge's segment
    test. The curve
    check above samples each interval at ``dense`` points and can miss a closest approach between them (by
    up to h^2 kappa / 8 for samples h apart: hundredths of a length unit on a long interval), and the
    polyline's spacing rests on it; the judge decides the plan, so the refinement asks it too."""
    points, times = sample_solution(sol, cfg.n_nodes, scenario, cfg.clearance)
    verdict = judge_paths(scenario, [points], stop_at_goal=False, times=[times])[0]
    if verdict.reason not in ("entered_zone", "out_of_bounds") or verdict.segment < 0 \
            or (verdict.reason == "out_of_bounds" and not _start_in_bounds(scenario)):
        return [], (points, times)
    k = min(verdict.segment, len(times) - 2)
    middle = (times[k] + times[k + 1]) / 2
    return [int(np.clip(np.searchsorted(sol.tf * sol.fractions, middle) - 1, 0, len(sol.fractions) - 2))], \
        (points, times)

TURN_TOLERANCE = 1e-3
"""Relative excess of curvature over 1 / turn radius that a turn-limited PS curve may show between its nodes
(the bound is imposed at the nodes); beyond it the interval is refined, and the plan fails if it stays."""


def turn_excess(scenario: Scenario, sol: Solution, cfg: PSConfig) -> tuple[float, list[int]]:
    """Largest curvature times the turn radius of the collocating polynomials (sampled densely in every
    interval), and the intervals where it exceeds 1 + TURN_TOLERANCE."""
    tau, dense = lgl_nodes(cfg.n_nodes), np.linspace(-1.0, 1.0, cfg.dense)
    m, diff = interpolation_matrix(tau, dense), lgl_diff_matrix(cfg.n_nodes)
    worst, bad = 0.0, []
    for i in range(len(sol.fractions) - 1):
        nodes = sol.x[interval_rows(i, cfg.n_nodes), 0:2]
        d1, d2 = m @ (diff @ nodes), m @ (diff @ diff @ nodes)
        cross = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        ratio = float((cross / np.maximum(np.linalg.norm(d1, axis=1), 1e-300) ** 3).max()) \
            * cfg.drives.turn_radius(scenario)
        worst = max(worst, ratio)
        if ratio > 1 + TURN_TOLERANCE:
            bad.append(i)
    return worst, bad


def refine(sol: Solution, bad: list[int], n_nodes: int):
    """Split the intervals in ``bad`` at their midpoints; the last solution, interpolated, is the guess. Each
    new interval lies inside one old one, whose polynomials give its states and controls (the controls the
    old interval's own, so that at a boundary each side keeps its own, as in the exact guess): a degree
    n_nodes - 1 polynomial restricted to a sub-interval is one of the same degree, so the guess meets the new
    mesh's collocated dynamics wherever the solution met the old one's."""
    f = list(sol.fractions)
    new = sorted(set(f) | {(f[i] + f[i + 1]) / 2 for i in bad})
    fractions = np.array(new)
    tau = lgl_nodes(n_nodes)
    x = np.empty(((len(fractions) - 1) * (n_nodes - 1) + 1, 4))
    u = np.empty((len(fractions) - 1, n_nodes, 2))
    for k in range(len(fractions) - 1):
        a, b = fractions[k], fractions[k + 1]
        i = min(int(np.searchsorted(sol.fractions, (a + b) / 2, side="right")) - 1, len(sol.fractions) - 2)
        lo, hi = sol.fractions[i], sol.fractions[i + 1]
        m = interpolation_matrix(tau, 2 * (a + (tau + 1) / 2 * (b - a) - lo) / (hi - lo) - 1)
        x[interval_rows(k, n_nodes)] = m @ sol.x[interval_rows(i, n_nodes)]
        u[k] = m @ sol.u[i]
    return fractions, x, u, sol.tf


def shift(sol: Solution, elapsed: float, n_nodes: int):
    """A solution ``elapsed`` seconds on, as the guess of the same problem from where the vehicle then is: the
    mesh's boundaries after that time, the first interval merged into the next where it would be shorter than
    a tenth of that one, each new interval's nodes from the old interval it lies in (as :func:`refine`);
    (fractions, x, u, t_f), or None where less than a tenth of the time is left (0 s on: the solution itself)."""
    tf = sol.tf - elapsed
    if not (0 <= elapsed and tf > 0.1 * sol.tf):
        return None
    bounds = sol.tf * np.asarray(sol.fractions)
    later = bounds[bounds > elapsed + 1e-9 * sol.tf]
    if len(later) >= 2 and later[0] - elapsed < 0.1 * (later[1] - later[0]):
        later = later[1:]
    edges = np.concatenate([[elapsed], later])
    fractions = (edges - elapsed) / tf
    fractions[-1] = 1.0
    tau = lgl_nodes(n_nodes)
    x = np.empty(((len(fractions) - 1) * (n_nodes - 1) + 1, 4))
    u = np.empty((len(fractions) - 1, n_nodes, 2))
    for k in range(len(edges) - 1):
        a, b = edges[k], edges[k + 1]
        i = min(int(np.searchsorted(bounds, (a + b) / 2, side="right")) - 1, len(bounds) - 2)
        lo, hi = bounds[i], bounds[i + 1]
        m = interpolation_matrix(tau, 2 * (a + (tau + 1) / 2 * (b - a) - lo) / (hi - lo) - 1)
        x[interval_rows(k, n_nodes)] = m @ sol.x[interval_rows(i, n_nodes)]
        u[k] = m @ sol.u[i]
    return fractions, x, u, tf
