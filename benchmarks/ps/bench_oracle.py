"""PS without the exact planner (``oracle="none"``: the grid guess, the mesh along it) against PS with it, in one
run: every built-in's grid and random layouts of the held-out stream, free vehicle. Per set: the share of the
exact-reachable starts solved and verified, the share within 0.1 % of the global optimum, the worst gap, and
the median and p99 time a path of each (and their ratio).

Targets: >= 99.9 % solved, >= 99 % within 0.1 %, median <= 3x the oracle-assisted PS's, p99 <= 1 s.

Run: .venv/bin/python -m benchmarks.ps.bench_oracle [--spacing 50] [--layouts 50] [--starts 8] [--seed 0]
"""

from __future__ import annotations

import argparse

import numpy as np

from benchmarks.common import grid, report
from nogo.layouts import HELD_OUT, random_layouts
from nogo.planners import plan
from nogo.planners.ps.planner import PSPlanner
from nogo.scenario import builtin_names, builtin_scenario
from nogo.vehicles.step import sample_starts

GAP = 1e-3


def measure(cases) -> dict:
    """``cases``: (scenario, start) pairs; both PS planners on each, interleaved."""
    with_oracle, without = PSPlanner(), PSPlanner(oracle="none")
    rows = []
    for s, start in cases:
        sc = s.with_start(*start)
        best = plan(sc, "exact")
        if not best.success:
            continue
        a, b = plan(sc, planner=with_oracle), plan(sc, planner=without)
        rows.append((best.length, a, b))
    n = len(rows)
    out = {"starts": n}
    for key, k in (("oracle", 1), ("none", 2)):
        ok = [r for r in rows if r[k].success]
        gaps = np.array([r[k].length / r[0] - 1 if r[0] > 0 else 0.0 for r in ok])
        ms = np.array([r[k].compute_seconds for r in rows]) * 1e3
        out[key] = {"solved": len(ok) / n, "within": float(np.sum(gaps <= GAP)) / n,
                    "worst_gap": float(gaps.max()) if len(gaps) else 0.0,
                    "median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99))}
    out["median_ratio"] = out["none"]["median_ms"] / out["oracle"]["median_ms"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing", type=float, default=50.0)
    ap.add_argument("--layouts", type=int, default=50)
    ap.add_argument("--starts", type=int, default=8, help="random starts per random layout (its own start too)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    sets = {name: [(builtin_scenario(name), p) for p in grid(builtin_scenario(name), args.spacing)]
            for name in builtin_names()}
    rng = np.random.default_rng(args.seed)
    layouts = random_layouts(args.layouts, args.seed, HELD_OUT)
    sets["random layouts"] = [(s, p) for s in layouts
                              for p in [s.start, *sample_starts(s, rng, args.starts - 1)]] if args.starts else []
    print(f"{'set':16} {'starts':>6} | {'solved':>7} {'<=0.1%':>7} {'worst':>9} {'med ms':>7} {'p99 ms':>7} | "
          f"no oracle: {'solved':>7} {'<=0.1%':>7} {'worst':>9} {'med ms':>7} {'p99 ms':>7} | ratio")
    numbers = {}
    for name, cases in sets.items():
        m = measure(cases)
        a, b = m["oracle"], m["none"]
        print(f"{name:16} {m['starts']:6d} | {a['solved']:7.2%} {a['within']:7.2%} {a['worst_gap']:9.2e} "
              f"{a['median_ms']:7.1f} {a['p99_ms']:7.1f} |            {b['solved']:7.2%} {b['within']:7.2%} "
              f"{b['worst_gap']:9.2e} {b['median_ms']:7.1f} {b['p99_ms']:7.1f} | {m['median_ratio']:5.2f}",
              flush=True)
        numbers[name.replace(" ", "_")] = m
    worst = {"solved": min(m["none"]["solved"] for m in numbers.values()),
             "within": min(m["none"]["within"] for m in numbers.values()),
             "median_ratio": max(m["median_ratio"] for m in numbers.values()),
             "p99_ms": max(m["none"]["p99_ms"] for m in numbers.values())}
    report(worst=worst, **numbers)


if __name__ == "__main__":
    main()
