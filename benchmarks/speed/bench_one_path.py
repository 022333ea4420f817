"""One path at a time, the paper's case (a vehicle plans one path, not a grid): a trained agent's rollout
against PS and the exact planner, in the same run, and their ratios (the paper claims the agent is "hundreds
of times faster" than PS).

Per agent file (e.g. the five seeds of the specialised agent): median over repeats of the compiled rollout
alone (the path and its judged events: `nogo.rl.rollout.compiled_rollout`), of `nogo.plan` with the agent's
planner made once (rollout, rewards, Plan, judge: a vehicle that loaded its agent and plans one path after
another), of `nogo.plan(scenario, "ddpg", agent=...)` (the planner made at every call), of `nogo.plan` with PS
(its planner made once, its NLP built before timing) and with the exact planner; with ``--critic-search 0
9`` each agent also with the critic's choice among 9 turns at each step (``AgentConfig.critic_search``).
Usage: .venv/bin/python -m benchmarks.speed.bench_one_path AGENT.zip [AGENT.zip ...] [--repeats 200] [--rounds 3]
       [--critic-search 0 9]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import nogo
from benchmarks.common import report
from nogo.report.timing import median_seconds
from nogo.rl.agent import load_agent
from nogo.rl.rollout import compiled_rollout


def median_ms(fn, repeats: int) -> float:
    return median_seconds(fn, repeats) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("agents", nargs="+")
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=3,
                    help="measure everything this many times over (PS again in each round, beside the agents)")
    ap.add_argument("--critic-search", type=int, nargs="+", default=[0])
    args = ap.parse_args()
    s = nogo.builtin_scenario("paper")
    start = np.array([s.start])
    ps, exact = nogo.make_planner("ps"), nogo.make_planner("exact")
    agents = [(path, load_agent(path, s)) for path in args.agents]
    rows = {}  # (path, k) -> per round (rollout ms, plan ms, PS ms)
    for r in range(args.rounds):
        ps_ms = median_ms(lambda: nogo.plan(s, planner=ps), max(args.repeats // 10, 5))
        exact_ms = median_ms(lambda: nogo.plan(s, planner=exact), args.repeats)
        print(f"round {r + 1}: PS {ps_ms:.2f} ms, exact {exact_ms:.3f} ms (nogo.plan, median)")
        print(f"{'agent':28} {'critic':>6} {'steps':>5} {'rollout ms':>10} {'plan ms':>8} {'made ms':>8} "
              f"{'PS/rollout':>10} {'PS/plan':>8}")
        for path, agent in agents:
            for k in args.critic_search:
                policy = agent.searching(k)
                planner = nogo.make_planner(agent.info.algo, agent=agent, critic_search=k)
                steps = nogo.plan(s, planner=planner).details["steps"]
                roll = median_ms(lambda: compiled_rollout(policy, s, start, None, s.max_steps), args.repeats)
                full = median_ms(lambda: nogo.plan(s, planner=planner), args.repeats)
                made = median_ms(lambda: nogo.plan(s, agent.info.algo, agent=agent, critic_search=k), args.repeats)
                rows.setdefault((path, k), []).append((roll, full, ps_ms))
                print(f"{path[-28:]:28} {k:6d} {steps:5d} {roll:10.3f} {full:8.3f} {made:8.3f} {ps_ms / roll:10.0f} "
                      f"{ps_ms / full:8.0f}")
    print(f"over {args.rounds} rounds (median, range):")
    numbers = {}
    for (path, k), v in rows.items():
        roll, full, ps_ms = (np.array(c) for c in zip(*v, strict=False))
        spread = [(roll, "rollout ms", ".3f"), (ps_ms / roll, "PS/rollout", ".0f"), (full, "plan ms", ".3f"),
                  (ps_ms / full, "PS/plan", ".0f")]
        print(f"{path[-28:]:28} critic {k}: " + ", ".join(
            f"{name} {statistics.median(x):{f}} ({min(x):{f}}-{max(x):{f}})" for x, name, f in spread))
        numbers[f"critic_{k}"] = {"rollout_ms": float(statistics.median(roll)),
                                  "ps_over_rollout": float(statistics.median(ps_ms / roll)),
                                  "ps_over_plan": float(statistics.median(ps_ms / full))}
    report(**numbers)


if __name__ == "__main__":
    main()
