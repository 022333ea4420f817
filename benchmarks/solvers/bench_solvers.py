"""NLP solvers side by side on the PS transcription: IPOPT, nogo's arc-search interior-point method
and its line-search twin, in one process, from the exact and the straight guess.

Run: .venv/bin/python -m benchmarks.solvers.bench_solvers [--spacing 250] [--inits exact straight] [--random N --seed S]
     [--solvers ipopt arcsearch linesearch] [--scenario NAME] [--vehicle free|turn-limited] [--one-nlp]
     [--mesh route|guess]
Per solver and guess: starts solved (judged success) and the share that agree with IPOPT's t_f within 1e-6
relative (``--one-nlp``: instead of whole plans, each guess's first NLP alone, the same problem from the same
point for every solver, before the planner's verification and refinements make the meshes differ: NLPs
converged and agreeing), median and worst iterations per plan, median seconds per plan, and median ratios
to IPOPT on the same starts (iterations, time); "<line it": the share of the starts both of nogo's variants
solved where the arc took fewer iterations than the line, and below the table those starts by the line's
iterations (where the line needs 2, the least a solve from these first multipliers takes, the arc ties).
Where a solver's t_f differs from IPOPT's, how many are below it and how many of IPOPT's answers there
stopped at its acceptable level rather than its tolerance. Targets (issue
12): 100 % converged and within 1e-6 of IPOPT; median iterations at or below IPOPT's; the arc fewer than the
line on >= 80 %; time within 3x of IPOPT's.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import dataclass

import numpy as np

from benchmarks.common import report
from nogo.maps.runner import grid_starts
from nogo.planners import plan
from nogo.planners.ps.guess import initial_guesses
from nogo.planners.ps.planner import PSPlanner
from nogo.planners.ps.solve import solve
from nogo.result import Plan
from nogo.scenario import Scenario, builtin_scenario
from nogo.solvers import SOLVERS
from nogo.vehicles.step import sample_starts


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
    ap.add_argument("--one-nlp", action="store_true", help="each guess's first NLP alone instead of whole plans")
    ap.add_argument("--mesh", choices=("route", "guess"), default="route",
                    help="PSConfig.mesh: the first mesh at the exact route's tangent points, or along the guess")
    args = ap.parse_args()
    names = ["ipopt"] + [n for n in SOLVERS if n in args.solvers and n != "ipopt"]
    s = builtin_scenario(args.scenario)
    if args.random:
        starts = sample_starts(s, np.random.default_rng(args.seed), args.random)  # none used in tuning
        what = f"{len(starts)} random starts (seed {args.seed})"
    else:
        starts = np.vstack([[s.start], grid(s, args.spacing)])
        what = f"the scenario's start and a grid of spacing {args.spacing:g} ({len(starts)} starts)"
    unit = "each guess's first NLP alone" if args.one_nlp else "whole plans"
    print(f"{args.scenario} scenario, {args.vehicle} vehicle: {what}, fixed speed, default mesh 4 x 8 "
          f"placed along the {args.mesh}, {unit}; one process")
    print(f"{'init':8} {'solver':10} {'solved':>7} {'=ipopt':>7} {'med it':>6} {'max it':>6} {'med ms':>7} "
          f"{'it/ipopt':>8} {'t/ipopt':>7} {'<line it':>8}   failures")
    by_init = {}
    for init in args.inits:
        results = {}
        for name in names:
            planner = PSPlanner(solver=name, init=init, vehicle=args.vehicle, mesh=args.mesh)
            plan(s, planner=planner)  # builds the NLP and the solver's functions
            solve_all = _first_nlps if args.one_nlp else _plans
            results[name] = solve_all(s, planner, starts, f"{init} {name}")
        _table(init, names, results)
        by_init[init] = results
    if len(by_init) > 1 and not args.one_nlp:
        _against_best_ipopt(by_init, names)
    report(**{init: {name: {"solved": float(np.mean([p.ok for p in rows])),
                            "median_iterations": float(statistics.median(p.iterations for p in rows)),
                            "median_ms": float(statistics.median(p.seconds for p in rows)) * 1e3}
                     for name, rows in results.items()} for init, results in by_init.items()})


def _against_best_ipopt(by_init: dict[str, dict[str, list[Row]]], names: list[str]) -> None:
    """Per guess and solver, the share of the starts solved within 1e-6 of, or below, the better of IPOPT's
    answers from all the guesses run (whole plans: one row per start, in the same order for every guess):
    IPOPT's own answer from a poor guess is not always its best."""
    inits = list(by_init)
    n = len(by_init[inits[0]]["ipopt"])
    best = [min((by_init[i]["ipopt"][k].tf for i in inits if by_init[i]["ipopt"][k].ok), default=float("nan"))
            for k in range(n)]
    print("within 1e-6 of, or below, the better of IPOPT's answers from the guesses " + ", ".join(inits) + ":")
    for init in inits:
        for name in names:
            rows = by_init[init][name]
            share = np.mean([r.ok and r.tf <= b * (1 + 1e-6) for r, b in zip(rows, best, strict=False)])
            print(f"  {init:8} {name:10} {share * 100:6.1f}%")


@dataclass(frozen=True)
class Row:
    """One solver's answer to one problem (a plan, or one first NLP)."""

    start: tuple[float, float]
    ok: bool
    tf: float
    iterations: int
    seconds: float
    status: str


def _table(init: str, names: list[str], results: dict[str, list[Row]]) -> None:
    ref = results["ipopt"]
    apart = []
    for name in names:
        rows = results[name]
        agree = [p.ok and r.ok and abs(p.tf / r.tf - 1) <= 1e-6 for p, r in zip(rows, ref, strict=False)]
        its = [p.iterations for p in rows]
        both = [i for i in range(len(rows)) if rows[i].ok and ref[i].ok]
        it_ratio = statistics.median(its[i] / max(ref[i].iterations, 1) for i in both) if both else float("nan")
        t_ratio = statistics.median(rows[i].seconds / ref[i].seconds for i in both) if both else float("nan")
        reasons = sorted({p.status for p in rows if not p.ok})
        line = results.get("linesearch")
        both_ours = [i for i in range(len(rows)) if line and rows[i].ok and line[i].ok]
        fewer = (f"{np.mean([its[i] < line[i].iterations for i in both_ours]) * 100:5.1f}%"
                 if name == "arcsearch" and both_ours else "     -")
        differ = [i for i in both if not agree[i]]
        apart += [(name, rows[i].start, rows[i].tf / ref[i].tf - 1, ref[i].status) for i in differ]
        print(f"{init:8} {name:10} {np.mean([p.ok for p in rows]) * 100:6.1f}% {np.mean(agree) * 100:6.1f}% "
              f"{statistics.median(its):6.0f} {max(its):6d} {statistics.median(p.seconds for p in rows) * 1e3:7.1f} "
              f"{it_ratio:8.2f} {t_ratio:7.2f} {fewer:>8}   {', '.join(reasons)}")
        if differ:  # IPOPT's answer is the reference, but not always its optimum: say where it may not be
            below = sum(rows[i].tf < ref[i].tf for i in differ)
            loose = sum(ref[i].status != "Solve_Succeeded" for i in differ)
            print(f"  {init} {name}: of the {len(differ)} solved apart from IPOPT's t_f, {below} below it; "
                  f"IPOPT stopped at its acceptable level (not its tolerance) on {loose}")
    for name, start, gap, status in apart[:12]:  # solved, but not to IPOPT's t_f: another local optimum, or worse
        print(f"  {init} {name}: from {start} t_f {gap:+.2e} relative to IPOPT's ({status})")
    if "arcsearch" in results and "linesearch" in results:
        _arc_against_line(init, results["arcsearch"], results["linesearch"])


def _arc_against_line(init: str, arc: list[Row], line: list[Row]) -> None:
    """Where the arc saves iterations: the starts both variants solved, grouped by the line's iterations, each
    group's share of them with fewer, as many and more for the arc."""
    pairs = [(a.iterations, b.iterations) for a, b in zip(arc, line, strict=False) if a.ok and b.ok]
    if not pairs:
        return
    parts = []
    for low, high in ((0, 2), (3, 3), (4, 7), (8, None)):
        group = [(a, b) for a, b in pairs if b >= low and (high is None or b <= high)]
        if group:
            counts = [sum(a < b for a, b in group), sum(a == b for a, b in group), sum(a > b for a, b in group)]
            label = f"<= {high}" if low == 0 else (f">= {low}" if high is None else
                                                   (f"{low}" if low == high else f"{low}-{high}"))
            parts.append(f"{label}: " + " / ".join(f"{100 * c / len(pairs):.1f}" for c in counts))
    print(f"  {init} arc against line, % of the starts by the line's iterations (fewer / as many / more): "
          + "; ".join(parts))


def _plans(s: Scenario, planner: PSPlanner, starts: np.ndarray, label: str) -> list[Row]:
    """One plan per start: solved means a judged success."""
    def row(start, p):
        return Row(start, p.success, p.travel_time, p.details.get("iterations", 0), p.compute_seconds,
                   p.details.get("status", p.reason))
    plans = _solve_all(s, planner, starts, label)
    return [row(tuple(float(v) for v in start), p) for start, p in zip(starts, plans, strict=True)]


def _first_nlps(s: Scenario, planner: PSPlanner, starts: np.ndarray, label: str) -> list[Row]:
    """Each start's first NLP per guess (the straight guess gives one per side of a blocking zone), solved
    once from the guess as the planner would start it; solved means the solver's own convergence."""
    cfg, out, t0 = planner.config, [], time.perf_counter()
    for k, p in enumerate(starts, 1):
        sc = planner.resolved(s.with_start(*p))
        guesses = initial_guesses(sc, cfg.init, cfg)
        shape, _ = planner.mesh_routes(sc)
        for guess in guesses.polylines:
            fractions, x, u, tf = planner.first_mesh(sc, guess, planner.intervals(guess, shape), shape,
                                                     guesses.corners)
            sol = solve(sc, cfg, fractions, x, u, tf, cfg.speed, guesses.good)
            out.append(Row(tuple(float(v) for v in p), sol.converged, sol.tf, sol.iterations, sol.seconds,
                           sol.status))
        if k % 100 == 0 or k == len(starts):
            print(f"{label}: {k}/{len(starts)} in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    return out


def _solve_all(s: Scenario, planner: PSPlanner, starts: np.ndarray, label: str) -> list[Plan]:
    """One plan per start, with a progress line on stderr every 100 starts (a whole grid takes an hour)."""
    out, t0 = [], time.perf_counter()
    for i, p in enumerate(starts, 1):
        out.append(plan(s.with_start(*p), planner=planner))
        if i % 100 == 0 or i == len(starts):
            print(f"{label}: {i}/{len(starts)} in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    return out


if __name__ == "__main__":
    main()
