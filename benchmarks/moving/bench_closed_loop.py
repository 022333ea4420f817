"""Every planner in closed loop on random threat scenarios of the held-out stream, against the clock (each
decision's compute charged against the 0.25 s period), beside the full-information optimum of each scenario.
Per planner: the share reaching the goal of the scenarios the optimum reaches, the median arrival time over the
optimum's, the decisions' median, p99 and largest time, the deadline misses; and success by the fastest zone's
speed. The any-layout agent (ddpg, and ddpg+ps from it) sees each zone where it is at each step.

Targets: the best planner >= 99 % with the median arrival within 5 % of the optimum; PS replanning meets the
period at p99 (misses <= 0.1 %); the agents decide in <= 0.3 ms.

Run: .venv/bin/python -m benchmarks.moving.bench_closed_loop [--threats 500] [--seed 1]
     [--agent results/agents/any_layout.zip] (an agent file that is missing is trained there first)
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmarks.common import report
from nogo.layouts import HELD_OUT
from nogo.reference import full_information
from nogo.report.moving import SPEED_BINS, fastest_zone, success_by_speed
from nogo.simulation.batch import Flight, outcome, summarise
from nogo.simulation.loop import SimulationConfig, simulate
from nogo.threats import random_threats


def agent_file(path: Path) -> Path:
    """The any-layout agent at ``path``, trained there with its preset first where it is missing."""
    if not path.is_file():
        from nogo.rl.config import new_agent_config
        from nogo.rl.train import train
        from nogo.scenario import Scenario
        print(f"training an any-layout agent into {path} (its preset, seed 0)", flush=True)
        path.parent.mkdir(parents=True, exist_ok=True)
        train(Scenario(), new_agent_config("any-layout", seed=0), path)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threats", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--agent", type=Path, default=None, help="an any-layout agent (none: no agent rows)")
    args = ap.parse_args()
    scenarios = random_threats(args.threats, args.seed, HELD_OUT)
    clocked, free = SimulationConfig(), SimulationConfig(deadline=False)
    methods = {"exact": ("exact", {}, clocked), "pursuit": ("pursuit", {}, clocked), "ps": ("ps", {}, clocked),
               "ps without the clock": ("ps", {}, free)}
    if args.agent is not None:
        agent = str(agent_file(args.agent))
        methods.update({"ddpg": ("ddpg", {"agent": agent}, clocked),
                        "ddpg+ps": ("ddpg+ps", {"agent": agent}, clocked)})
    flights: dict[str, list[Flight]] = {m: [] for m in methods}
    speeds = []
    for k, s in enumerate(scenarios):
        ref = full_information(s, to="neighbourhood")
        speeds.append(fastest_zone(s))
        for label, (m, options, config) in methods.items():  # every planner a scenario, so load falls alike
            flights[label].append(Flight(simulate(s, m, options, config), ref))
        if (k + 1) % 25 == 0 or k + 1 == len(scenarios):
            done = ", ".join(f"{m} {summarise(f).success:.1%}" for m, f in flights.items())
            print(f"{k + 1}/{len(scenarios)} scenarios: {done}", flush=True)
    numbers = {}
    for m, fs in flights.items():
        summary = summarise(fs).to_dict()
        summary["success_by_speed"] = success_by_speed([outcome(f) for f in fs], speeds)
        summary["median_ms"], summary["p99_ms"] = 1e3 * summary["decision_median"], 1e3 * summary["decision_p99"]
        numbers[m.replace("+", "_").replace(" ", "_")] = summary
        print(f"{m:8} reached {summary['success']:.2%} of {summary['solvable']}, arrival +"
              f"{summary['arrival_gap_median']:.2%} (median), decisions {1e3 * summary['decision_median']:.3f} ms "
              f"median, p99 {1e3 * summary['decision_p99']:.1f} ms, max {1e3 * summary['decision_max']:.0f} ms, "
              f"misses {summary['deadline_misses']} of {summary['decisions']}, "
              f"{summary['failed_decisions']} with no new path in time; by speed "
              f"{summary['success_by_speed']}", flush=True)
    ranked = [m for m in numbers if m != "ps_without_the_clock"]  # the winners are of the clocked runs
    best = max(ranked, key=lambda m: numbers[m]["success"])
    fastest = min(ranked, key=lambda m: numbers[m]["decision_p99"])
    earliest = min(ranked, key=lambda m: numbers[m]["arrival_gap_median"])
    report(best=best, best_success=numbers[best]["success"], best_gap=numbers[best]["arrival_gap_median"],
           fastest=fastest, earliest=earliest, speed_bins=list(SPEED_BINS), **numbers)


if __name__ == "__main__":
    main()
