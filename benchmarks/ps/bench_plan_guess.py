"""PS from a step vehicle's rollout as the initial guess, shortened (the default) and as it is
(``guess_as_is``), on the built-in scenarios: the same check as ``bench_agent_ps.py`` without needing an agent
trained for each layout (the rollout is the pursuit controller's, a Plan like an agent's).

For random starts outside the zones and the goal's neighbourhood (uniform within the bounds less 50, fixed
seed), headed at the goal, whose pursuit rollout reaches the neighbourhood: share solved (verified), share
within 0.1 % of the exact optimum of the same vehicle, the worst gap, median time per plan and median IPOPT
iterations, for each vehicle the scenario allows; both variants in one process, one after the other per row.

Usage: .venv/bin/python -m benchmarks.ps.bench_plan_guess [--scenarios goal_behind narrow_gap separate three_zones]
       [--starts 40] [--seed 11]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from benchmarks.common import report
from nogo.errors import NogoError
from nogo.planners import plan
from nogo.planners.ps.config import PSConfig
from nogo.planners.ps.planner import PSPlanner
from nogo.scenario import builtin_scenario, with_start_unchecked
from nogo.shortest.dubins import check_turn_radius
from nogo.vehicles.pursuit import pursuit_plans
from nogo.vehicles.step import initial_headings

GAP = 1e-3


def random_starts(s, rng, n: int) -> np.ndarray:
    lo = np.array([b[0] for b in s.bounds]) + 50
    hi = np.array([b[1] for b in s.bounds]) - 50
    out = []
    while len(out) < n:
        p = rng.uniform(lo, hi)
        if all(math.dist(p, z.center) > z.radius for z in s.zones) and math.dist(p, s.goal) > s.goal_radius:
            out.append(p)
    return np.array(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["goal_behind", "narrow_gap", "separate", "three_zones"])
    ap.add_argument("--starts", type=int, default=40)
    ap.add_argument("--seed", type=int, default=11)
    args = ap.parse_args()
    print(f"{'scenario':12} {'vehicle':12} {'guess':9} {'starts':>6} {'solved':>6} {'gap<=0.1%':>9} {'max gap':>9} "
          f"{'median ms':>9} {'med it':>6}")
    worst, share = 0.0, 1.0
    for name in args.scenarios:
        s = builtin_scenario(name)
        starts = random_starts(s, np.random.default_rng(args.seed), args.starts)
        heads = initial_headings(s, starts)
        rollouts = pursuit_plans(s, starts, heads, s.max_steps)
        vehicles = ["free"]
        try:
            check_turn_radius(s)
            vehicles.append("turn-limited")
        except NogoError:
            pass  # a zone narrower than the turn: the turn-limited vehicle is refused there
        for vehicle in vehicles:
            for as_is in (False, True):
                ms, its, gaps, solved, n = [], [], [], 0, 0
                for start, heading, rollout in zip(starts, heads, rollouts, strict=False):
                    if not rollout.success:
                        continue
                    n += 1
                    sc = with_start_unchecked(s, start, heading if vehicle == "turn-limited" else None)
                    t0 = time.perf_counter()
                    p = PSPlanner(PSConfig(init=rollout, vehicle=vehicle, guess_as_is=as_is)).plan(sc)
                    ms.append((time.perf_counter() - t0) * 1e3)
                    its.append(p.details.get("iterations", 0))
                    if p.success:
                        solved += 1
                        gaps.append(p.length / plan(sc, "exact", vehicle=vehicle).length - 1)
                gaps = np.array(gaps)
                worst = max(worst, float(gaps.max()) if len(gaps) else 0.0)
                share = min(share, solved / max(n, 1))
                print(f"{name:12} {vehicle:12} {'as is' if as_is else 'shortened':9} {n:6d} {solved:6d} "
                      f"{int(np.sum(gaps <= GAP)):9d} {gaps.max():9.2e} {np.median(ms):9.1f} {np.median(its):6.1f}",
                      flush=True)
    report(solved_share=share, worst_gap=worst)


if __name__ == "__main__":
    main()
