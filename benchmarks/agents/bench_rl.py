"""RL agents: training time to the paper's two stages, grid success of a general agent, inference speed.

Run: .venv/bin/python -m benchmarks.agents.bench_rl [--seeds 0 1 2] [--general-budget 150000] [--skip-general]
Targets: specialised reaches the goal within 60 s, both stages under 3 min, travel time <= 5.75 s
with the defaults; general agent >= 97 % of the grid within 5 minutes of training.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks.common import grid, report, spread
from nogo.planners import exact_length, plan, plan_many
from nogo.planners.agent import AgentPlanner
from nogo.rl.config import GENERAL, new_agent_config
from nogo.rl.train import resume, train
from nogo.scenario import Scenario
from nogo.shortest.oracle import exact_length_to_neighbourhood


def specialised(seeds, folder: Path) -> dict:
    s = Scenario()
    print(f"exact optimum from (400, 400): to the goal {exact_length(s) / s.speed:.4f} s, to its neighbourhood "
          f"(r = {s.goal_radius:g}) {exact_length_to_neighbourhood(s) / s.speed:.4f} s; paper DDPG 5.75 s "
          "(stage 1), 5.5 s (stage 2), counted as steps x 0.25 s")
    print(f"{'seed':>4} {'stage':>5} {'stopped':>10} {'env steps':>9} {'wall s':>7} {'attempts':>8} "
          f"{'reached':>7} {'steps':>5} {'travel s':>8} {'to nbhd s':>9}")
    steps, walls = [], []
    for seed in seeds:
        out = folder / f"spec_{seed}.zip"
        agent = train(s, new_agent_config("specialised", seed=seed), out)
        _row(seed, 1, agent, s)
        agent = resume(out)  # the second stage's preset
        _row(seed, 2, agent, s)
        steps.append(plan(s, agent.info.algo, agent=agent).details["steps"])
        walls.append(sum(st.wall_seconds for st in agent.info.stages))
    return {"specialised_steps": spread(steps), "specialised_seconds": spread(walls)}


def _row(seed, stage, agent, s) -> None:
    st = agent.info.stages[-1]
    p = plan(s, agent.info.algo, agent=agent)
    steps = st.env_steps_all_attempts or st.env_steps
    wall = st.wall_seconds_all_attempts or st.wall_seconds
    print(f"{seed:>4} {stage:>5} {st.stopped:>10} {steps:>9} {wall:>7.1f} {max(len(st.attempts), 1):>8} "
          f"{p.success!s:>7} {p.details['steps']:>5} {p.travel_time:>8.2f} "
          f"{p.details['time_to_neighbourhood']:>9.3f}")


def general(seed: int, budget: int, folder: Path):
    s = Scenario()
    cfg = new_agent_config("general", s, seed=seed, budget_steps=budget)
    agent = train(s, cfg, folder / f"general_{seed}.zip")
    st = agent.info.stages[-1]
    starts = grid(s)
    steps = 2 * s.max_steps
    plans = plan_many(s, starts, agent.info.algo, agent=agent, steps=steps)
    ok = np.array([p.success for p in plans])
    ref = np.array([p.success for p in plan_many(s, starts, "pursuit", steps=steps)])
    print(f"\ngeneral agent, seed {seed}: {st.env_steps} env steps, {st.wall_seconds:.1f} s of training")
    print(f"  grid starts reached ({steps} steps): {ok.mean() * 100:.1f} % of {len(starts)}; "
          f"reference controller: {ref.mean() * 100:.1f} %")
    print(f"  of the {int((~ok).sum())} failures, {int((~ok & ~ref).sum())} are starts where the reference "
          "controller finds no path either (vehicle facing into the zone)")
    p = plan(s, agent.info.algo, agent=agent)
    print(f"  from (400, 400): {p.reason}, {p.details['steps']} steps, {p.travel_time:.2f} s")
    return agent


def inference(agent) -> dict:
    s = Scenario()
    planner = AgentPlanner(agent=agent)
    one = statistics.median(_time(lambda: planner.plan(s)) for _ in range(30))
    starts = grid(s)
    batch = statistics.median(_time(lambda: planner.plan_many(s, starts)) for _ in range(5))
    ps = [plan(s, "ps").compute_seconds for _ in range(10)][1:]
    print(f"\ninference: one path {one * 1e3:.2f} ms; the {len(starts)}-start grid as one batch "
          f"{batch * 1e3:.1f} ms; PS solve on the same start {statistics.median(ps) * 1e3:.1f} ms "
          f"(ratio PS / DDPG path: {statistics.median(ps) / one:.0f})")
    return {"one_path_ms": one * 1e3, "ps_over_agent": statistics.median(ps) / one}


def _time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--general-budget", type=int, default=GENERAL.budget_steps)
    ap.add_argument("--skip-general", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(1)  # as nogo train does
    with tempfile.TemporaryDirectory() as d:
        numbers = specialised(args.seeds, Path(d))
        if not args.skip_general:
            numbers.update(inference(general(args.seeds[0], args.general_budget, Path(d))))
    report(**numbers)


if __name__ == "__main__":
    main()
