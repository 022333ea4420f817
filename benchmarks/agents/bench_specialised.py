"""The specialised preset where nobody tuned it: on every built-in scenario and on random layouts of the held-out
stream (nogo.layouts, HELD_OUT), over several seeds, each agent trained as the paper does (stage 1, then stage 2
with smaller noise, `nogo train` then `nogo train --resume`), then rolled out from its scenario's start.

Target (each layout, each seed): reaches the goal in at most the proven fewest steps + 1, training <= 3 minutes.
Prints one line per (layout, seed): steps, fewest steps, training seconds; reports the share of runs that meet
the target, the worst steps over the fewest and the slowest training.
Usage: .venv/bin/python -m benchmarks.agents.bench_specialised [--layouts 10] [--seeds 0 1 2 3 4]
       [--builtins NAME ...] [--out /tmp/nogo_specialised]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import torch

from benchmarks.common import report
from nogo.layouts import HELD_OUT, random_layouts
from nogo.planners import plan
from nogo.rl.config import new_agent_config
from nogo.rl.train import resume, train
from nogo.scenario import builtin_names, builtin_scenario

TARGET_SECONDS = 180.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", type=int, default=10, help="random layouts of the held-out stream")
    ap.add_argument("--layout-seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--builtins", nargs="*", default=None, help="built-in scenarios (default: all)")
    ap.add_argument("--out", default="/tmp/nogo_specialised")
    args = ap.parse_args()
    torch.set_num_threads(1)
    layouts = [(name, builtin_scenario(name)) for name in (builtin_names() if args.builtins is None
                                                             else args.builtins)]
    layouts += [(f"held_out_{k}", s) for k, s in
                enumerate(random_layouts(args.layouts, args.layout_seed, HELD_OUT))]
    print(f"{'layout':14} {'seed':>4} {'steps':>5} {'fewest':>6} {'train s':>8}  met")
    runs = []
    for name, s in layouts:
        fewest = plan(s, "step-optimum")
        best = fewest.details.get("steps") if fewest.success else None
        for seed in args.seeds:
            out = Path(args.out) / f"{name}_seed{seed}.zip"
            t0 = time.perf_counter()
            agent = train(s, new_agent_config("specialised", seed=seed), out, overwrite=True)
            agent = resume(out)
            seconds = time.perf_counter() - t0
            p = plan(s, agent.info.algo, agent=agent)
            steps = p.details["steps"] if p.success else None
            met = steps is not None and best is not None and steps <= best + 1 and seconds <= TARGET_SECONDS
            runs.append({"layout": name, "seed": seed, "steps": steps, "fewest": best, "seconds": seconds,
                         "met": met})
            print(f"{name:14} {seed:4d} {steps if steps is not None else '-':>5} {best if best else '-':>6} "
                  f"{seconds:8.1f}  {'yes' if met else 'no'}", flush=True)
    over = [r["steps"] - r["fewest"] for r in runs if r["steps"] is not None and r["fewest"] is not None]
    report(runs=len(runs), met_share=sum(r["met"] for r in runs) / max(len(runs), 1),
           reached_share=sum(r["steps"] is not None for r in runs) / max(len(runs), 1),
           worst_over=max(over, default=math.nan), slowest_seconds=max(r["seconds"] for r in runs),
           layouts=len(layouts), seeds=len(args.seeds), per_run=runs)


if __name__ == "__main__":
    main()
