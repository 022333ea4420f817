"""Exact planner timings: one path (one zone, five zones) and the 51 x 51 grid of starts, vectorised.

Run: .venv/bin/python -m benchmarks.exact.bench_exact
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks.common import median_seconds, report
from nogo.planners import ExactPlanner, exact_lengths, plan
from nogo.scenario import Scenario, Zone
from nogo.shortest.oracle import shortest_route


def five_zones() -> Scenario:
    zones = (Zone((0.0, 0.0), 150.0), Zone((250.0, 150.0), 80.0), Zone((-250.0, -100.0), 90.0),
             Zone((100.0, -300.0), 70.0), Zone((-150.0, 250.0), 100.0))
    return Scenario(name="five", zones=zones, start=(450.0, 450.0), goal=(-400.0, -450.0))


def main() -> None:
    paper, five = Scenario(), five_zones()
    planner = ExactPlanner()
    rows = [
        ("one zone: length only (shortest_route)", median_seconds(lambda: shortest_route(paper), number=200)),
        ("one zone: ExactPlanner.plan (route + points)", median_seconds(lambda: planner.plan(paper), number=200)),
        ("one zone: nogo.plan (plan + judge)", median_seconds(lambda: plan(paper, "exact"), number=200)),
        ("five zones: ExactPlanner.plan", median_seconds(lambda: planner.plan(five), number=20)),
        ("five zones: nogo.plan (plan + judge)", median_seconds(lambda: plan(five, "exact"), number=20)),
    ]
    xs = np.arange(-500.0, 500.0 + 10.0, 20.0)
    starts = np.column_stack([a.ravel() for a in np.meshgrid(xs, xs)])
    rows.append((f"grid {len(starts)} starts, one zone, exact_lengths",
                 median_seconds(lambda: exact_lengths(paper, starts), number=20)))
    rows.append((f"grid {len(starts)} starts, five zones, exact_lengths",
                 median_seconds(lambda: exact_lengths(five, starts), repeats=3, number=1)))
    print(f"paper case: length {shortest_route(paper).length:.9f}, five zones: "
          f"{shortest_route(five).length:.6f}")
    width = max(len(name) for name, _ in rows)
    for name, sec in rows:
        unit = f"{sec * 1e6:10.1f} us" if sec < 1e-2 else f"{sec * 1e3:10.2f} ms"
        print(f"{name:<{width}}  {unit}")
    finite = np.isfinite(exact_lengths(paper, starts))
    print(f"grid starts outside the zone: {int(finite.sum())} of {len(starts)}; "
          f"nan (inside): {int((~finite).sum())}; any inf: {bool(np.isinf(exact_lengths(paper, starts)).any())}")
    assert math.isclose(shortest_route(paper).length, 1053.497485530459, abs_tol=1e-9)
    report(one_path_ms=rows[2][1] * 1e3, five_zones_ms=rows[4][1] * 1e3, grid_ms=rows[5][1] * 1e3,
           grid_five_zones_ms=rows[6][1] * 1e3, grid_starts=len(starts))


if __name__ == "__main__":
    main()
