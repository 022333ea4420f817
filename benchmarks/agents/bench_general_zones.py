"""General DDPG agents on every built-in scenario with several zones(the target: the agent reaches at
least 99 % of the starts the step vehicle's reference calls feasible), trained as `nogo reproduce --quick`
trains them (the GENERAL preset, 80,000 steps), seed 0; then the agent's map and the vehicle's map over the
51 x 51 grid (heading at the goal; the vehicle's classes only, saved beside the agents and reused).

Prints per scenario: training seconds, grid share reached, vehicle-feasible starts, share of them reached,
and starts the agent reaches that the vehicle reference does not call feasible (should be none).
Usage: .venv/bin/python -m benchmarks.agents.bench_general_zones [--budget 80000] [--seed 0] [--observation zones]
       [--scenarios NAME ...] [--out /tmp/gen]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from benchmarks.common import report
from nogo.maps.runner import MapSpec, run_map
from nogo.rl.config import new_agent_config
from nogo.rl.train import train
from nogo.scenario import builtin_names, builtin_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=80_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="/tmp/nogo_general_zones")
    ap.add_argument("--scenarios", nargs="*", default=None)
    ap.add_argument("--observation", default=None, help="the agents' observation layout (default: the preset's)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    out = Path(args.out)
    print(f"{'scenario':12} {'train s':>7} {'grid':>6} {'feasible':>8} {'reached':>8} {'share':>7} {'beyond':>6}")
    shares = {}
    for name in args.scenarios or [n for n in builtin_names() if len(builtin_scenario(n).zones) > 1]:
        s = builtin_scenario(name)
        t0 = time.perf_counter()
        tag = "" if args.observation is None else f"_{args.observation}"
        path = out / f"{name}_seed{args.seed}{tag}.zip"
        changes = {} if args.observation is None else {"observation": args.observation}
        if not path.is_file():
            train(s, new_agent_config("general", s, budget_steps=args.budget, seed=args.seed, **changes), path)
        seconds = time.perf_counter() - t0
        agent = run_map(s, MapSpec("ddpg", options={"agent": str(path)}))
        vehicle = run_map(s, MapSpec("step-optimum", options={"classes_only": True}), out / f"vehicle_{name}")
        feasible = {(r.ix, r.iy) for r in vehicle.rows if r.class_ == "feasible"}
        reached = {(r.ix, r.iy) for r in agent.rows if r.success}
        print(f"{name:12} {seconds:7.0f} {agent.success_rate * 100:5.1f}% {len(feasible):8d} "
              f"{len(reached & feasible):8d} {len(reached & feasible) / len(feasible) * 100:6.2f}% "
              f"{len(reached - feasible):6d}", flush=True)
        shares[name] = len(reached & feasible) / len(feasible)
    report(worst_share=min(shares.values()), shares=shares)


if __name__ == "__main__":
    main()
