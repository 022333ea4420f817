"""NLP solvers side by side on the PS transcription (issue 12): IPOPT, nogo's arc-search interior-point method
and its line-search twin, in one process, from the exact and the straight guess.

Run: .venv/bin/python benchmarks/bench_solvers.py [--spacing 250] [--inits exact straight] [--random N --seed S]
     [--solvers ipopt arcsearch linesearch] [--scenario NAME] [--vehicle free|turn-limited]
Per solver and guess: starts solved (judged success) and the share that agree with IPOPT's t_f within 1e-6
relative, median and worst iterations per plan, median seconds per plan, and median ratios to IPOPT on the
same starts (iterations, time); "<line it": the share of the starts both of nogo's variants solved where the
arc took fewer iterations than the line. Where a solver's t_f differs from IPOPT's, how many are below it and
how many of IPOPT's answers there stopped at its acceptable level rather than its tolerance. Targets (issue
12): 100 % converged and within 1e-6 of IPOPT; median iterations at or below IPOPT's; the arc fewer than the
line on >= 80 %; time within 3x of IPOPT's.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from nogo.maps.feasibility import grid_starts
from nogo.planners import plan
from nogo.planners.ps.planner import PSPlanner
from nogo.scenario import Scenario, builtin_scenario
from nogo.solvers import SOLVERS
from nogo.vehicle import sample_starts


def grid(s: Scenario, spacing: float) -> np.ndarray:
    """The map's grid over [-500, 500]^2 (outside every zone), less the goal itself."""
    _, starts, _ = grid_starts(s, 500.0, spacing)
    return starts[np.linalg.norm(starts - np.asarray(s.goal), axis=1) > 1e-6]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spacing", type=float, default=250.0)
    ap.add_argument("--inits", nargs="+", default=["exact", "straight"])
    ap.add_argument("--random", type=int, default=0, help="instead of the grid, this many random starts")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solvers", nargs="+", default=list(SOLVERS), choices=SOLVERS,
                    help="solvers to run (IPOPT always runs: it is the reference)")
    ap.add_argument("--scenario", default="paper", help="a built-in scenario's name (nogo scenarios)")
    ap.add_argument("--vehicle", choices=("free", "turn-limited"), default="free")
    args = ap.parse_args()
    names = ["ipopt"] + [n for n in SOLVERS if n in args.solvers and n != "ipopt"]
    s = builtin_scenario(args.scenario)
    if args.random:
        starts = sample_starts(s, np.random.default_rng(args.seed), args.random)  # none used in tuning
        what = f"{len(starts)} random starts (seed {args.seed})"
    else:
        starts = np.vstack([[s.start], grid(s, args.spacing)])
        what = f"the scenario's start and a grid of spacing {args.spacing:g} ({len(starts)} starts)"
    print(f"{args.scenario} scenario, {args.vehicle} vehicle: {what}, fixed speed, default mesh 4 x 8; one process")
    print(f"{'init':8} {'solver':10} {'solved':>7} {'=ipopt':>7} {'med it':>6} {'max it':>6} {'med ms':>7} "
          f"{'it/ipopt':>8} {'t/ipopt':>7} {'<line it':>8}   failures")
    for init in args.inits:
        results = {}
        for name in names:
            planner = PSPlanner(solver=name, init=init, vehicle=args.vehicle)
            plan(s, planner=planner)  # builds the NLP and the solver's functions
            results[name] = _solve_all(s, planner, starts, f"{init} {name}")
        ref = results["ipopt"]
        apart = []
        for name in names:
            rows = results[name]
            ok = [p.success for p in rows]
            agree = [p.success and r.success and abs(p.travel_time / r.travel_time - 1) <= 1e-6
                     for p, r in zip(rows, ref)]
            its = [p.details.get("iterations", 0) for p in rows]
            ms = [p.compute_seconds * 1e3 for p in rows]
            both = [i for i in range(len(rows)) if rows[i].success and ref[i].success]
            it_ratio = statistics.median(its[i] / max(ref[i].details["iterations"], 1) for i in both) if both \
                else float("nan")
            t_ratio = statistics.median(rows[i].compute_seconds / ref[i].compute_seconds for i in both) if both \
                else float("nan")
            reasons = sorted({p.reason for p in rows if not p.success})
            line = results.get("linesearch")
            both_ours = [i for i in range(len(rows)) if line and rows[i].success and line[i].success]
            fewer = (f"{np.mean([its[i] < line[i].details['iterations'] for i in both_ours]) * 100:5.1f}%"
                     if name == "arcsearch" and both_ours else "     -")
            differ = [i for i in both if not agree[i]]
            apart += [(name, starts[i], rows[i].travel_time / ref[i].travel_time - 1) for i in differ]
            print(f"{init:8} {name:10} {np.mean(ok) * 100:6.1f}% {np.mean(agree) * 100:6.1f}% "
                  f"{statistics.median(its):6.0f} {max(its):6d} {statistics.median(ms):7.1f} {it_ratio:8.2f} "
                  f"{t_ratio:7.2f} {fewer:>8}   {', '.join(reasons)}")
            if differ:  # IPOPT's answer is the reference, but not always its optimum: say where it may not be
                below = sum(rows[i].travel_time < ref[i].travel_time for i in differ)
                loose = sum(ref[i].details.get("status") != "Solve_Succeeded" for i in differ)
                print(f"  {init} {name}: of the {len(differ)} solved apart from IPOPT's t_f, {below} below it; "
                      f"IPOPT stopped at its acceptable level (not its tolerance) on {loose}")
        for name, start, gap in apart[:12]:  # solved, but not to IPOPT's t_f: another local optimum, or worse
            print(f"  {init} {name}: from {tuple(float(v) for v in start)} t_f {gap:+.2e} relative to IPOPT's")


def _solve_all(s: Scenario, planner: PSPlanner, starts: np.ndarray, label: str) -> list:
    """One plan per start, with a progress line on stderr every 100 starts (a whole grid takes an hour)."""
    out, t0 = [], time.perf_counter()
    for i, p in enumerate(starts, 1):
        out.append(plan(s.with_start(*p), planner=planner))
        if i % 100 == 0 or i == len(starts):
            print(f"{label}: {i}/{len(starts)} in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    return out


if __name__ == "__main__":
    main()
