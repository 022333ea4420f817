"""The step vehicle's reference over the paper's grid: every start classified (feasible with a path,
infeasible with a proof, unknown), the fewest steps proven where the bound closes, and the time it takes.

Targets (the vehicle issue): heading at the goal, unknown = 0, the optimum proven for every feasible start,
the whole grid in at most 60 s on this 2-core machine. Pursuit's own figures are printed beside it.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from nogo.maps.feasibility import grid_starts
from nogo.planners import discrete, plan_many
from nogo.scenario import Scenario


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--heading", type=float, nargs="*", default=None,
                    help="fixed start headings, radians (default: at the goal)")
    ap.add_argument("--without-heading-bound", action="store_true",
                    help="switch the heading-aware step bound off (what it adds, side by side)")
    args = ap.parse_args()
    if args.without_heading_bound:
        discrete.heading_steps_bound = lambda *a: 0
    s = Scenario()
    _, starts, _ = grid_starts(s, 500.0, 20.0)
    starts = starts[np.linalg.norm(starts - np.asarray(s.goal), axis=1) > s.goal_radius]
    print(f"{'heading':>8} {'starts':>6} {'feasible':>8} {'infeasible':>10} {'unknown':>7} {'optimal':>7} "
          f"{'pursuit ok':>10} {'pursuit =LB':>11} {'seconds':>7}")
    for heading in (args.heading or [None]):
        heads = None if heading is None else np.full(len(starts), heading)
        t0 = time.perf_counter()
        plans = plan_many(s, starts, "vehicle", headings=heads, steps=2 * s.max_steps)
        seconds = time.perf_counter() - t0
        pursuit = plan_many(s, starts, "pursuit", headings=heads, steps=2 * s.max_steps)
        c = Counter(p.details["class"] for p in plans)
        optimal = sum(p.success and p.details["steps"] == p.details["steps_lower_bound"] for p in plans)
        lb = {i: p.details["steps_lower_bound"] for i, p in enumerate(plans)}
        pursuit_lb = sum(q.success and q.details["steps"] == lb[i] for i, q in enumerate(pursuit))
        name = "goal" if heading is None else f"{heading:.3f}"
        print(f"{name:>8} {len(starts):>6} {c['feasible']:>8} {c['infeasible']:>10} {c['unknown']:>7} {optimal:>7} "
              f"{sum(q.success for q in pursuit):>10} {pursuit_lb:>11} {seconds:>7.1f}")


if __name__ == "__main__":
    main()
