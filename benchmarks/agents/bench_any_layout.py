"""One agent for every layout: the any-layout preset trained once (``nogo train --agent any-layout``), then
scored on held-out random layouts it never saw and on every built-in scenario (``nogo evaluate``), its one-path
time, and the combined method (``ddpg+ps``) from it on held-out layouts.

Targets: on the held-out layouts (spacing 50) >= 99 % of the step vehicle's feasible starts overall and >= 97 %
on the worst decile; on the built-ins (spacing 20) >= 99 %; median steps <= the fewest + 1; training <= 20
minutes; one path <= 0.3 ms median; the combined method 100 % of the exact-reachable starts, gap <= 0.1 %.
Training time is of trainings run ``--jobs`` at a time, each on one core.
Usage: .venv/bin/python -m benchmarks.agents.bench_any_layout [--seeds 0 1] [--agent FILE.zip] [--budget STEPS]
       [--layouts 100] [--builtin-spacing 20] [--ps-layouts 10] [--ps-spacing 100] [--workers 2] [--jobs 2]
       [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks.common import report
from nogo.layouts import HELD_OUT, random_layouts
from nogo.maps.executor import LocalExecutor
from nogo.maps.runner import MapSpec, run_map
from nogo.planners import make_planner, plan
from nogo.processes import worker_pool
from nogo.report.held_out import evaluate_agent
from nogo.report.timing import median_seconds
from nogo.rl.agent import load_agent
from nogo.rl.config import new_agent_config
from nogo.rl.train import train
from nogo.scenario import Scenario

GAP = 1e-3


def trained(seed: int, budget: int | None, out: Path) -> tuple[Path, float]:
    torch.set_num_threads(1)
    path = out / f"any_layout_seed{seed}.zip"
    changes = {"seed": seed} if budget is None else {"seed": seed, "budget_steps": budget}
    t0 = time.perf_counter()
    train(Scenario(), new_agent_config("any-layout", **changes), path, progress=False, overwrite=True)
    return path, time.perf_counter() - t0


def train_all(seeds: list[int], budget: int | None, out: Path, jobs: int) -> dict[int, tuple[Path, float]]:
    """Each seed's agent, ``jobs`` trainings at a time (each on one core)."""
    if jobs == 1 or len(seeds) == 1:
        return {seed: trained(seed, budget, out) for seed in seeds}
    with worker_pool(jobs, fresh=True) as pool:  # torch fresh in each, and the trainings die with this process
        futures = {seed: pool.submit(trained, seed, budget, out) for seed in seeds}
        return {seed: f.result() for seed, f in futures.items()}


def one_path_ms(path: Path, layouts: list[Scenario]) -> float:
    agent = load_agent(path)
    planner = make_planner(agent.info.algo, agent=agent)
    return statistics.median(median_seconds(lambda s=s: plan(s, planner=planner), 20) * 1e3 for s in layouts)


def combined(path: Path, layouts: list[Scenario], spacing: float, oracle: str) -> dict:
    """ddpg+ps from the agent over the layouts' grids: the share of the exact-reachable starts solved, the
    worst gap and the share within 0.1 %; ``oracle`` ``exact`` (the exact route may replace the guess) or
    ``none`` (the rollout is the only guess)."""
    reached = reachable = 0
    gaps = []
    for s in layouts:
        rows = run_map(s, MapSpec("ddpg+ps", spacing=spacing, options={"agent": str(path), "oracle": oracle})).rows
        exact = [r for r in rows if math.isfinite(r.exact_time)]
        reachable += len(exact)
        reached += sum(r.success for r in exact)
        gaps += [r.gap for r in exact if r.success and math.isfinite(r.gap)]
    return {"share": reached / max(reachable, 1), "worst_gap": max(gaps, default=math.nan),
            "within": float(np.mean([g <= GAP for g in gaps])) if gaps else math.nan}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--agent", help="score this agent instead of training one a seed")
    ap.add_argument("--budget", type=int, default=None, help="training steps (default: the preset's)")
    ap.add_argument("--layouts", type=int, default=100)
    ap.add_argument("--layout-seed", type=int, default=0)
    ap.add_argument("--builtin-spacing", type=float, default=20.0)
    ap.add_argument("--ps-layouts", type=int, default=10)
    ap.add_argument("--ps-spacing", type=float, default=100.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--jobs", type=int, default=2, help="trainings at a time (each on one core)")
    ap.add_argument("--out", default="/tmp/nogo_any_layout")
    args = ap.parse_args()
    runs = []
    agents = {None: (Path(args.agent), math.nan)} if args.agent else train_all(args.seeds, args.budget,
                                                                               Path(args.out), args.jobs)
    scored = {}
    with LocalExecutor(args.workers) as executor:  # before this process runs torch: its workers fork
        for seed, (path, _) in agents.items():
            scored[seed] = (evaluate_agent(str(path), args.layouts, args.layout_seed, 50.0, executor=executor),
                            evaluate_agent(str(path), 0, 0, args.builtin_spacing, builtins=True, executor=executor))
            print(f"seed {seed}: held-out {scored[seed][0].share():.2%}", flush=True)
    torch.set_num_threads(1)
    layouts = random_layouts(args.ps_layouts, args.layout_seed, HELD_OUT)
    for seed, (path, seconds) in agents.items():
        held, builtins = scored[seed]
        run = {"seed": seed, "train_seconds": seconds, "share": held.share(), "worst_decile": held.worst_decile(),
               "builtin_worst": min(s.share() for s in builtins.layouts),
               "builtins": {s.name: s.share() for s in builtins.layouts},
               "steps_over": held.median_steps_over(), "pursuit_share": held.share("pursuit"),
               "pursuit_worst_decile": held.worst_decile("pursuit"),
               "one_path_ms": one_path_ms(path, layouts[:10]),
               "combined": combined(path, layouts, args.ps_spacing, "exact") if args.ps_layouts else {},
               "combined_no_oracle": combined(path, layouts, args.ps_spacing, "none") if args.ps_layouts else {}}
        runs.append(run)
        print(f"seed {seed}: training {seconds:.0f} s; held-out {run['share']:.2%} (worst decile "
              f"{run['worst_decile']:.2%}), built-ins worst {run['builtin_worst']:.2%} {run['builtins']}, "
              f"steps +{run['steps_over']:.0f}, pursuit {run['pursuit_share']:.2%}; one path "
              f"{run['one_path_ms']:.3f} ms; ddpg+ps {run['combined']}, no oracle {run['combined_no_oracle']}",
              flush=True)

    def spread(key):
        values = [r[key] for r in runs if not (isinstance(r[key], float) and math.isnan(r[key]))]
        return {"median": statistics.median(values), "min": min(values), "max": max(values)} if values else {}

    report(share=spread("share"), worst_decile=spread("worst_decile"), builtin_worst=spread("builtin_worst"),
           steps_over=spread("steps_over"), train_seconds=spread("train_seconds"), one_path_ms=spread("one_path_ms"),
           pursuit_share=spread("pursuit_share"),
           combined_share=min((r["combined"].get("share", math.nan) for r in runs), default=math.nan),
           combined_worst_gap=max((r["combined"].get("worst_gap", math.nan) for r in runs), default=math.nan),
           combined_no_oracle_share=min((r["combined_no_oracle"].get("share", math.nan) for r in runs),
                                        default=math.nan),
           combined_no_oracle_within=min((r["combined_no_oracle"].get("within", math.nan) for r in runs),
                                         default=math.nan),
           runs=runs)


if __name__ == "__main__":
    main()
