"""The free vehicle's PS with its start heading pinned (``start_heading`` a number): random starts (none used
in tuning) times evenly spread headings, on built-in scenarios, with PSConfig options side by side.

Run: .venv/bin/python -m benchmarks.ps.bench_pinned [--scenarios paper three_zones goal_behind] [--starts 12]
     [--headings 8] [--seed 0] [--refinements 3 6]
Per scenario and max_refinements: plans solved, failures by reason (out_of_bounds and entered_zone with no
refinement are a start so close to the bounds or a zone, headed at them, that a smooth curve leaves them
before it can turn: the free vehicle's exact path turns at once), refinements used at most, total seconds.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import math
import time

import numpy as np

from benchmarks.common import report
from nogo.planners import plan
from nogo.scenario import builtin_scenario
from nogo.vehicles.step import sample_starts


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenarios", nargs="+", default=["paper", "three_zones", "goal_behind"])
    ap.add_argument("--starts", type=int, default=12)
    ap.add_argument("--headings", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--refinements", type=int, nargs="+", default=[3, 6])
    args = ap.parse_args()
    headings = np.linspace(-math.pi, math.pi, args.headings, endpoint=False)
    print(f"{args.starts} random starts (seed {args.seed}) x {args.headings} headings per scenario, free vehicle, "
          "PS from the exact guess")
    print(f"{'scenario':12} {'max_ref':>7} {'solved':>9} {'most ref':>8} {'seconds':>8}   failures")
    solved_by_cap: dict[int, list[float]] = {}
    for name in args.scenarios:
        base = builtin_scenario(name)
        starts = sample_starts(base, np.random.default_rng(args.seed), args.starts)
        for cap in args.refinements:
            t0, solved, most, failures = time.perf_counter(), 0, 0, collections.Counter()
            for start in starts:
                for h in headings:
                    s = dataclasses.replace(base, start=(float(start[0]), float(start[1])), start_heading=float(h))
                    p = plan(s, "ps", max_refinements=cap)
                    most = max(most, p.details.get("refinements", 0))
                    if p.success:
                        solved += 1
                    else:
                        failures[f"{p.reason} ({p.details.get('refinements', 0)} ref)"] += 1
            n = len(starts) * len(headings)
            solved_by_cap.setdefault(cap, []).append(solved / n)
            print(f"{name:12} {cap:7d} {solved:4d} / {n:<3d} {most:8d} {time.perf_counter() - t0:8.1f}   "
                  + ", ".join(f"{k}: {v}" for k, v in sorted(failures.items())))
    report(**{f"solved_{cap}": min(shares) for cap, shares in solved_by_cap.items()})


if __name__ == "__main__":
    main()
