"""A solution as a path: its polynomials sampled densely enough that the chords keep the clearance, and its
length by quadrature."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from nogo.motion import edge_distances
from nogo.planners.ps.lgl import interpolation_matrix, lgl_diff_matrix, lgl_nodes, lgl_weights
from nogo.planners.ps.solve import Solution
from nogo.planners.ps.transcription import interval_rows
from nogo.scenario import Scenario

MAX_POLYLINE_POINTS = 100_000
"""Most points a returned PS path has (the judge checks whatever is returned)."""


def interval_polynomials(sol: Solution, n_nodes: int, n_points: int):
    """Dense samples of each interval's collocating polynomial: list of (times, positions)."""
    tau = lgl_nodes(n_nodes)
    at = np.linspace(-1.0, 1.0, n_points)
    m = interpolation_matrix(tau, at)
    out = []
    for i in range(len(sol.fractions) - 1):
        rows = interval_rows(i, n_nodes)
        a, b = sol.fractions[i], sol.fractions[i + 1]
        out.append((sol.tf * (a + (at + 1) / 2 * (b - a)), m @ sol.x[rows, 0:2]))
    return out


def sample_solution(sol: Solution, n_nodes: int, scenario: Scenario, clearance: float):
    """The path as a polyline, each interval sampled by what it passes near: a chord of an arc of length ds
    whose curvature is at most kappa strays at most ds^2 kappa / 8 from it, so chords of ds = sqrt(4 g / kappa)
    keep within half the interval's clearance g from the nearest zone (g >= clearance r once verified).
    Straight stretches and stretches far from every zone get few points; a small zone elsewhere adds none."""
    tau, dense = lgl_nodes(n_nodes), np.linspace(-1.0, 1.0, 64)
    m, diff = interpolation_matrix(tau, dense), lgl_diff_matrix(n_nodes)
    radii = np.array([z.radius for z in scenario.zones])
    n_intervals = len(sol.fractions) - 1
    cap = max(n_nodes, MAX_POLYLINE_POINTS // n_intervals)
    pts, times = [sol.x[:1, 0:2]], [np.zeros(1)]
    for i in range(n_intervals):
        nodes = sol.x[interval_rows(i, n_nodes), 0:2]
        pos, d1, d2 = m @ nodes, m @ (diff @ nodes), m @ (diff @ diff @ nodes)
        speed = np.linalg.norm(d1, axis=1)
        kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.maximum(speed, 1e-300) ** 3
        a, b = sol.fractions[i], sol.fractions[i + 1]
        dist = edge_distances(scenario.zones, pos, sol.tf * (a + (dense + 1) / 2 * (b - a)))
        nearest = int(np.argmin(dist.min(axis=0)))
        gap = max(float(dist.min()), clearance * radii[nearest])
        arc = float(np.linalg.norm(np.diff(pos, axis=0), axis=1).sum())
        k_max = 2.0 * float(kappa.max())  # curvature may peak between the dense samples
        ds = math.sqrt(4.0 * gap / k_max) if k_max > 0 else arc
        n = min(max(n_nodes, math.ceil(arc / max(ds, 1e-300)) + 1), cap)
        (t, p), = interval_polynomials(_one_interval(sol, i, n_nodes), n_nodes, n)
        pts.append(p[1:])
        times.append(t[1:])
    return np.concatenate(pts), np.concatenate(times)


def _one_interval(sol: Solution, i: int, n_nodes: int) -> Solution:
    rows = interval_rows(i, n_nodes)
    return replace(sol, fractions=sol.fractions[i:i + 2], x=sol.x[rows], u=sol.u[i:i + 1])


def quadrature_length(sol: Solution, n_nodes: int) -> float:
    """Path length by eq. (15)'s quadrature: sum_i h_i / 2 sum_k w_k |V_ik|."""
    w = lgl_weights(n_nodes)
    total = 0.0
    for i in range(len(sol.fractions) - 1):
        rows = interval_rows(i, n_nodes)
        h = sol.tf * (sol.fractions[i + 1] - sol.fractions[i])
        total += h / 2 * float(w @ np.linalg.norm(sol.x[rows, 2:4], axis=1))
    return total


def _speed_range(sol: Solution) -> tuple[float, float]:
    v = np.linalg.norm(sol.x[:, 2:4], axis=1)
    return float(v.min()), float(v.max())
