"""The turn-limited vehicle: the exact planner (nogo.shortest.dubins) against the turn-limited PS planner on
random poses (start and heading), one zone (paper), three zones (three_zones, whose smallest zone, 90,
is tighter than the default turn radius 96.6: turn radius 80 there) and two (separate), to the goal and to its
neighbourhood.

Prints, per scenario and end: poses, exact per path (median ms), PS per path (median ms), the relative gap
PS / exact - 1 (median, max), how many exceed 0.05 %, and PS failures; then the paper case's PS time (median
of repeats). Usage: .venv/bin/python -m benchmarks.ps.bench_turn_limited [--poses 100] [--seed 0]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np

import nogo
from benchmarks.common import report
from nogo.planners.base import make_planner
from nogo.scenario import builtin_scenario, point_is_free, with_start_unchecked


def random_poses(scenario, n: int, rng) -> list[tuple[np.ndarray, float]]:
    (x0, x1), (y0, y1) = scenario.bounds
    out = []
    while len(out) < n:
        p = rng.uniform([x0, y0], [x1, y1])
        if point_is_free(scenario, tuple(p)) and math.dist(p, scenario.goal) > scenario.goal_radius:
            out.append((p, float(rng.uniform(-math.pi, math.pi))))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--verbose", action="store_true", help="name the poses whose gap exceeds 0.05 %%")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    print(f"{'scenario':12} {'to':13} {'poses':>5} {'exact ms':>9} {'ps ms':>7} {'gap med':>9} {'gap max':>9} "
          f"{'>0.05%':>6} {'ps fail':>7} {'exact fail':>10}")
    worst, failed = 0.0, 0
    for name, turn_radius in (("paper", None), ("three_zones", 80.0), ("separate", None)):
        base = dataclasses.replace(builtin_scenario(name), turn_radius=turn_radius)  # three_zones: 90 < 96.6
        poses = random_poses(base, args.poses, rng)
        for to in ("goal", "neighbourhood"):
            exact = make_planner("exact", vehicle="turn-limited", to=to)
            ps = make_planner("ps", vehicle="turn-limited", to=to)
            t_e, t_p, gaps, fails, none = [], [], [], 0, 0
            for p, h in poses:
                s = with_start_unchecked(base, p, h)
                t0 = time.perf_counter()
                e = nogo.plan(s, planner=exact)
                t_e.append(time.perf_counter() - t0)
                if not e.success:
                    none += 1
                    q = nogo.plan(s, planner=ps)  # exact says none: PS must not find one either
                    if q.success and e.reason == "unreachable":
                        print(f"  PS found a path where exact found none: {p.tolist()} heading {h}")
                    continue
                t0 = time.perf_counter()
                q = nogo.plan(s, planner=ps)
                t_p.append(time.perf_counter() - t0)
                if not q.success:
                    fails += 1
                    continue
                gaps.append(q.length / e.length - 1)
                if gaps[-1] > 5e-4 and args.verbose:
                    print(f"  gap {gaps[-1]:.2e} from {p.tolist()} heading {h}")
            g = np.array(gaps)
            worst, failed = max(worst, float(g.max())), failed + fails
            print(f"{name:12} {to:13} {len(poses):5d} {np.median(t_e) * 1e3:9.3f} {np.median(t_p) * 1e3:7.1f} "
                  f"{np.median(g):9.2e} {g.max():9.2e} {(g > 5e-4).sum():6d} {fails:7d} {none:10d}")
            if (g < -1e-9).any():
                print(f"  PS shorter than exact on {(g < -1e-9).sum()} poses (min gap {g.min():.3e})")
    s = builtin_scenario("paper")
    ps = make_planner("ps", vehicle="turn-limited")
    nogo.plan(s, planner=ps)
    times = []
    for _ in range(20):
        t0 = time.perf_counter()
        nogo.plan(s, planner=ps)
        times.append(time.perf_counter() - t0)
    print(f"paper case, turn-limited PS to the goal: median {np.median(times) * 1e3:.1f} ms over 20 "
          f"(min {min(times) * 1e3:.1f}, max {max(times) * 1e3:.1f})")
    report(worst_gap=worst, ps_failed=failed, paper_ms=float(np.median(times)) * 1e3)


if __name__ == "__main__":
    main()
