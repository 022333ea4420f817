"""The combined method (an agent's rollout as the PS planner's initial guess) against PS from its two other
guesses, the exact path and a straight line, over the paper's grid, in one run: share of the starts with a
verified path, share within 0.1 % of the exact optimum of the same vehicle, and time per path.

Targets: the combined method reaches 100 % of the starts outside the zone (free vehicle) and 100 %
of the vehicle-feasible starts (turn-limited), gap <= 0.1 %, median time per path <= 30 ms and below
``init="straight"`` in the same run.

Usage: .venv/bin/python -m benchmarks.ps.bench_agent_ps AGENT.zip [--vehicle free|turn-limited] [--spacing 20]
       [--guesses exact straight agent agent-as-is] [--solver ipopt|arcsearch|linesearch]
("agent": the rollout shortened first, the default; "agent-as-is": ``guess_as_is=True``)
(serial, one process: the times per path are not shared with another solve).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from benchmarks.common import report
from nogo.maps.runner import MapSpec, run_map
from nogo.planners.agent import AgentPlanner
from nogo.scenario import Scenario

GAP = 1e-3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("agent")
    ap.add_argument("--vehicle", choices=("free", "turn-limited"), default="free")
    ap.add_argument("--spacing", type=float, default=20.0)
    ap.add_argument("--solver", default="ipopt", help="the PS planner's NLP solver (PSConfig.solver)")
    ap.add_argument("--guesses", nargs="+", choices=("exact", "straight", "agent", "agent-as-is"),
                    default=["exact", "straight", "agent"], help="which rows to run (default: the first three)")
    args = ap.parse_args()
    s = Scenario()
    planner = AgentPlanner(agent=args.agent)  # loaded once
    agent = planner.agent
    planner.plan(s)  # the compiled rollout loaded (about 0.6 s, once a process), not timed in a map
    vehicle = {"vehicle": args.vehicle, "solver": args.solver}
    runs = {"exact": ("ps, exact guess", MapSpec("ps", spacing=args.spacing, options=dict(vehicle, init="exact"))),
            "straight": ("ps, straight guess",
                         MapSpec("ps", spacing=args.spacing, options=dict(vehicle, init="straight"))),
            "agent": (f"{agent.info.algo}+ps (agent's rollout)",
                      MapSpec(f"{agent.info.algo}+ps", spacing=args.spacing, options=dict(vehicle, agent=agent))),
            "agent-as-is": (f"{agent.info.algo}+ps, rollout as is",
                            MapSpec(f"{agent.info.algo}+ps", spacing=args.spacing,
                                    options=dict(vehicle, agent=agent, guess_as_is=True)))}
    runs = [(k, *runs[k]) for k in args.guesses]
    print(f"vehicle {args.vehicle}, solver {args.solver}, grid spacing {args.spacing:g}")
    print(f"{'guess':28} {'starts':>6} {'reachable':>9} {'solved':>7} {'gap<=0.1%':>9} {'max gap':>9} "
          f"{'median ms':>9} {'p90 ms':>7} {'map s':>6}")
    numbers = {}
    for key, name, spec in runs:
        result = run_map(s, spec)
        rows = result.rows
        reachable = [r for r in rows if math.isfinite(r.exact_time)]
        solved = [r for r in reachable if r.success]
        gaps = np.array([r.gap for r in solved])
        ms = np.array([r.compute_seconds for r in rows]) * 1e3
        print(f"{name:28} {len(rows):6d} {len(reachable):9d} {100 * len(solved) / len(reachable):6.2f}% "
              f"{100 * np.mean(gaps <= GAP) * len(solved) / len(reachable):8.2f}% {100 * gaps.max():8.4f}% "
              f"{np.median(ms):9.1f} {np.percentile(ms, 90):7.1f} {result.seconds:6.1f}")
        numbers[key.replace("-", "_")] = {"solved": len(solved) / len(reachable), "worst_gap": float(gaps.max()),
                         "median_ms": float(np.median(ms))}
        misses = [f"({r.x:g}, {r.y:g}) " + (f"{100 * r.gap:+.3f} %" if r.success else r.reason)
                  for r in reachable if not (r.success and r.gap <= GAP)]
        if misses:
            print(f"{'':28} not solved within 0.1 %: " + ", ".join(misses[:10]) + (" ..." if len(misses) > 10 else ""))
    report(**numbers)


if __name__ == "__main__":
    main()
