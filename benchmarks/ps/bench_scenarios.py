"""PS against the exact planner on every built-in scenario(the target: PS reaches 100 % of the starts
the exact planner reaches, gap <= 0.1 %), the 51 x 51 grid, default options, two worker processes.

Prints per scenario: grid starts, exact successes, PS successes among them, PS failures by reason, the
largest and median gap, wall time of each map.
Usage: .venv/bin/python -m benchmarks.ps.bench_scenarios [--spacing 20] [--workers 2]
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from benchmarks.common import report
from nogo.maps.executor import LocalExecutor
from nogo.maps.runner import MapSpec, run_map
from nogo.scenario import builtin_names, builtin_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing", type=float, default=20.0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    print(f"{'scenario':12} {'starts':>6} {'exact ok':>8} {'ps ok':>6} {'ps of exact':>11} {'gap max':>9} "
          f"{'gap med':>9} {'exact s':>7} {'ps s':>6}  ps failures")
    shares, worst = [], 0.0
    with LocalExecutor(args.workers) as pool:
        for name in builtin_names():
            s = builtin_scenario(name)
            t0 = time.perf_counter()
            exact = run_map(s, MapSpec("exact", spacing=args.spacing))
            t1 = time.perf_counter()
            ps = run_map(s, MapSpec("ps", spacing=args.spacing), executor=pool)
            t2 = time.perf_counter()
            reached = {(r.ix, r.iy) for r in exact.rows if r.success}
            ok = [r for r in ps.rows if r.success]
            both = [r for r in ok if (r.ix, r.iy) in reached]
            gaps = np.array([r.gap for r in both])
            fails = Counter(r.reason for r in ps.rows if not r.success and (r.ix, r.iy) in reached)
            print(f"{name:12} {len(exact.rows):6d} {len(reached):8d} {len(ok):6d} "
                  f"{len(both) / len(reached) * 100:10.2f}% {gaps.max():9.2e} {np.median(gaps):9.2e} "
                  f"{t1 - t0:7.2f} {t2 - t1:6.1f}  {dict(fails) or '-'}")
            shares.append(len(both) / len(reached))
            worst = max(worst, float(gaps.max()))
    report(ps_of_exact=min(shares), worst_gap=worst)


if __name__ == "__main__":
    main()
