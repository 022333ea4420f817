"""Pseudo-spectral planner: the paper case (both speed models, exact vs straight guess) and every grid start.

Run: .venv/bin/python -m benchmarks.ps.bench_ps [--grid-spacing 20] [--repeats 15] [--no-grid]
Targets: paper case gap <= 0.1 %, median solve <= 50 ms; grid success 100 %, worst gap <= 0.5 %.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from benchmarks.common import grid, report
from nogo.planners import exact_lengths, plan
from nogo.planners.ps.planner import PSPlanner
from nogo.scenario import Scenario


def paper_rows(repeats: int) -> dict:
    s = Scenario()
    best = exact_lengths(s, [s.start])[0] / s.speed
    print(f"paper case, default mesh 4 x 8; exact optimum {best:.6f} s; median of {repeats} solves "
          "(NLP already built)")
    print(f"{'speed':6} {'init':9} {'travel s':>9} {'gap %':>8} {'median ms':>10} {'iters':>6} {'refine':>6}")
    out = {}
    for speed in ("fixed", "max"):
        for init in ("exact", "straight"):
            planner = PSPlanner(speed=speed, init=init)
            t0 = time.perf_counter()
            plan(s, planner=planner)  # builds (and caches) the NLP
            build = time.perf_counter() - t0
            times = []
            for _ in range(repeats):
                p = plan(s, planner=planner)
                times.append(p.compute_seconds)
            gap = (p.travel_time / best - 1) * 100
            print(f"{speed:6} {init:9} {p.travel_time:9.5f} {gap:8.4f} {statistics.median(times) * 1e3:10.1f} "
                  f"{p.details['iterations']:6d} {p.details['refinements']:6d}   (first call {build * 1e3:.0f} ms)")
            out[f"{speed}_{init}"] = {"gap": gap / 100, "median_ms": statistics.median(times) * 1e3,
                                      "iterations": p.details["iterations"]}
    return out


def grid_rows(spacing: float) -> dict:
    s = Scenario()
    starts = grid(s, spacing)
    best = exact_lengths(s, starts) / s.speed
    print(f"\ngrid -500..500 spacing {spacing:g}: {len(starts)} starts outside the zone, one process")
    print(f"{'speed':6} {'success %':>9} {'median gap %':>12} {'worst gap %':>11} {'median ms':>9} "
          f"{'p95 ms':>7} {'max ms':>7} {'total s':>8}")
    out = {}
    for speed in ("fixed", "max"):
        planner = PSPlanner(speed=speed)
        plan(s, planner=planner)
        ok, gaps, secs, failures = [], [], [], []
        t0 = time.perf_counter()
        for start, b in zip(starts, best, strict=False):
            p = plan(s.with_start(*start), planner=planner)
            ok.append(p.success)
            secs.append(p.compute_seconds)
            if not p.success:
                failures.append((tuple(start), p.reason))
            elif b > 0:  # b = 0: the start is the goal
                gaps.append(p.travel_time / b - 1)
        total = time.perf_counter() - t0
        g, t = np.array(gaps) * 100, np.array(secs) * 1e3
        print(f"{speed:6} {np.mean(ok) * 100:9.2f} {np.median(g):12.5f} {g.max():11.5f} {np.median(t):9.1f} "
              f"{np.percentile(t, 95):7.1f} {t.max():7.1f} {total:8.1f}")
        for f in failures[:10]:
            print("   failed:", f)
        out[speed] = {"success": float(np.mean(ok)), "worst_gap": float(g.max()) / 100,
                      "median_ms": float(np.median(t)), "total_s": total}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grid-spacing", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--no-grid", action="store_true")
    args = ap.parse_args()
    numbers = {"paper": paper_rows(args.repeats)}
    if not args.no_grid:
        numbers["grid"] = grid_rows(args.grid_spacing)
    report(**numbers)


if __name__ == "__main__":
    main()
