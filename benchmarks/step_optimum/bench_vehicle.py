"""The step vehicle's reference over the paper's grid: every start classified (feasible with a path,
infeasible with a proof, unknown), the fewest steps proven where the bound closes, and the time it takes.

Targets (the vehicle issue): heading at the goal, unknown = 0, the optimum proven for every feasible start,
the whole grid in at most 60 s on this 2-core machine. Pursuit's own figures are printed beside it.

``--random N --seed S``: N random layouts instead (1-3 zones of radius 40-200, start and goal anywhere in
the bounds, turn limits 17-69 degrees, a random start heading, 40 steps allowed), one start each: the
classes, the proofs, how many step counts are proven and how far the others are from their bound.

``--wrap-windows 3``: the grid with the wrap bound's 3-link windows only (the default tries 3, then 4);
``--wrap-work 0`` leaves the wrap bound out.

``--workers N``: the grid as ``nogo map --method step-optimum`` runs it, in N worker processes (its 21 starts
inside the goal's neighbourhood, trivially feasible, are left out of the counts as above); default: one
process, no pool.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

from benchmarks.common import report
from nogo.errors import ScenarioError
from nogo.maps.executor import LocalExecutor
from nogo.maps.runner import MapSpec, grid_starts, run_map
from nogo.planners import plan, plan_many
from nogo.scenario import Scenario, scenario_from_dict
from nogo.vehicles.step_optimum import search as step_search


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--heading", type=float, nargs="*", default=None,
                    help="fixed start headings, radians (default: at the goal)")
    ap.add_argument("--without-heading-bound", action="store_true",
                    help="switch the heading-aware step bound off (what it adds, side by side)")
    ap.add_argument("--random", type=int, default=0, help="this many random layouts instead of the grid")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--wrap-windows", type=int, nargs="+", default=None,
                    help="the wrap bound's window sizes (default: the library's)")
    ap.add_argument("--wrap-work", type=int, default=None, help="the wrap bound's budget, boxes")
    ap.add_argument("--workers", type=int, default=0, help="worker processes, as nogo map runs the grid")
    args = ap.parse_args()
    wrap = {k: v for k, v in (("wrap_windows", args.wrap_windows and tuple(args.wrap_windows)),
                              ("wrap_work", args.wrap_work)) if v is not None}
    if args.without_heading_bound:
        step_search.heading_steps_bound = lambda *a: 0
    if args.random:
        random_layouts(args.random, args.seed)
        return
    s = Scenario()
    _, starts, _ = grid_starts(s, 500.0, 20.0)
    starts = starts[np.linalg.norm(starts - np.asarray(s.goal), axis=1) > s.goal_radius]
    print(f"{'heading':>8} {'starts':>6} {'feasible':>8} {'infeasible':>10} {'unknown':>7} {'optimal':>7} "
          f"{'pursuit ok':>10} {'pursuit =LB':>11} {'seconds':>7}")
    numbers = {}
    for heading in (args.heading or [None]):
        heads = None if heading is None else np.full(len(starts), heading)
        t0 = time.perf_counter()
        if args.workers:
            plans = _map_plans(s, starts, heading, wrap, args.workers)
        else:
            plans = plan_many(s, starts, "step-optimum", headings=heads, steps=2 * s.max_steps, **wrap)
        seconds = time.perf_counter() - t0
        pursuit = plan_many(s, starts, "pursuit", headings=heads, steps=2 * s.max_steps)
        c = Counter(p.details["class"] for p in plans)
        optimal = sum(p.success and p.details["steps"] == p.details["steps_lower_bound"] for p in plans)
        lb = {i: p.details["steps_lower_bound"] for i, p in enumerate(plans)}
        pursuit_lb = sum(q.success and q.details["steps"] == lb[i] for i, q in enumerate(pursuit))
        name = "goal" if heading is None else f"{heading:.3f}"
        print(f"{name:>8} {len(starts):>6} {c['feasible']:>8} {c['infeasible']:>10} {c['unknown']:>7} {optimal:>7} "
              f"{sum(q.success for q in pursuit):>10} {pursuit_lb:>11} {seconds:>7.1f}")
        numbers[name] = {"unknown": c["unknown"], "optimal_share": optimal / max(c["feasible"], 1), "seconds": seconds}
    report(**numbers)


@dataclass(frozen=True)
class _Answer:
    """What the summary reads of a plan, from a map's row."""

    success: bool
    details: dict


def _map_plans(s: Scenario, starts: np.ndarray, heading, wrap: dict, workers: int) -> list[_Answer]:
    """The grid through the map runner in ``workers`` processes, as ``nogo map --method step-optimum`` (steps:
    twice the scenario's), answers in the order of ``starts``."""
    with LocalExecutor(workers) as pool:
        result = run_map(s, MapSpec("step-optimum", heading=heading, options=wrap), executor=pool)
    rows = {(r.x, r.y): r for r in result.rows}
    return [_Answer(r.success, {"class": r.class_, "steps": r.steps, "steps_lower_bound": r.steps_lower_bound})
            for r in (rows[(float(x), float(y))] for x, y in starts)]


def random_layouts(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    scenarios = []
    while len(scenarios) < n:
        zones = [{"center": [float(x) for x in rng.uniform(-250, 250, 2)], "radius": float(rng.uniform(40, 200))}
                 for _ in range(int(rng.integers(1, 4)))]
        doc = {"zones": zones, "start": [float(x) for x in rng.uniform(-450, 450, 2)],
               "goal": [float(x) for x in rng.uniform(-450, 450, 2)], "max_steps": 40,
               "max_turn": float(rng.choice([0.3, 0.5236, 0.8, 1.2])),
               "start_heading": float(rng.uniform(-np.pi, np.pi))}
        try:
            scenarios.append(scenario_from_dict(doc))
        except ScenarioError:
            continue
    t0 = time.perf_counter()
    plans = [plan(s, "step-optimum") for s in scenarios]
    seconds = time.perf_counter() - t0
    c = Counter(p.details["class"] for p in plans)
    proofs = Counter(p.details["proof"] for p in plans if p.details["class"] == "infeasible")
    feasible = [p for p in plans if p.success]
    gaps = np.array([p.details["steps"] - p.details["steps_lower_bound"] for p in feasible])
    print(f"{n} random layouts (seed {seed}): feasible {c['feasible']}, infeasible {c['infeasible']} "
          f"({', '.join(f'{k} {v}' for k, v in sorted(proofs.items()))}), unknown {c['unknown']}")
    print(f"  step count proven for {int((gaps == 0).sum())} of {len(feasible)} feasible; the others above their "
          f"bound by {', '.join(f'{g}: {int((gaps == g).sum())}' for g in sorted(set(gaps.tolist()) - {0}))} steps; "
          f"steps in all {int(sum(p.details['steps'] for p in feasible))}")
    print(f"  {seconds:.1f} s ({seconds / n:.2f} s a layout, longest "
          f"{max(p.compute_seconds for p in plans):.1f} s)")
    report(layouts=n, unknown=c["unknown"], proven_share=float((gaps == 0).mean()) if len(gaps) else 1.0,
           seconds=seconds)


if __name__ == "__main__":
    main()
