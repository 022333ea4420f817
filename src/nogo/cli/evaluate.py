"""``nogo evaluate``: an any-layout agent on random layouts it never saw (:mod:`nogo.report.held_out`)."""

from __future__ import annotations

import argparse
import json
import sys

from nogo.cli.common import EXIT_INTERRUPTED, MAX_WORKERS, ProgressBar, image_path, percent, whole_in
from nogo.layouts import MAX_LAYOUTS
from nogo.maps.executor import EXECUTORS, make_executor
from nogo.planners.base import require
from nogo.report.held_out import check_evaluation, evaluate_agent, median_or_nan
from nogo.result import jsonable

WORST_SHOWN = 4
"""Layouts the figure shows: the worst by the agent's share."""


def add_commands(sub) -> None:
    e = sub.add_parser("evaluate", help="an any-layout agent on held-out random layouts: the share of the step "
                                        "vehicle's feasible starts it reaches, its steps, against pursuit")
    e.add_argument("--agent", required=True, metavar="FILE.zip", help="an agent of nogo train --agent any-layout")
    e.add_argument("--layouts", type=whole_in(0, MAX_LAYOUTS), default=100, metavar="N",
                   help="random layouts of the held-out stream (default 100)")
    e.add_argument("--seed", type=whole_in(0, 2**32 - 1), default=0, help="seed of the layouts (default 0)")
    e.add_argument("--spacing", type=float, default=50.0, help="grid spacing of each layout's starts over "
                                                               "[-500, 500]^2 (default 50)")
    e.add_argument("--builtins", action="store_true", help="the built-in scenarios too")
    e.add_argument("--critic-search", type=int, default=0, metavar="N",
                   help="plan with the critic's choice among the actor's turn and N evenly spread ones (default 0)")
    e.add_argument("--json", action="store_true", help="the result as JSON on stdout")
    e.add_argument("--figure", type=image_path, metavar="IMAGE", help="the worst layouts: the feasible starts the "
                                                                      "agent reached and missed")
    e.add_argument("--executor", choices=EXECUTORS, default="local")
    e.add_argument("--workers", type=whole_in(1, MAX_WORKERS), help="processes (default: all cores)")
    e.add_argument("--address", help="Ray cluster address (with --executor ray)")
    e.add_argument("--trust", action="store_true", help="an agent file of the older pickled layout (only one "
                                                        "whose source you trust)")
    e.set_defaults(run=_cmd_evaluate)


def _cmd_evaluate(args: argparse.Namespace) -> int:
    require("stable_baselines3", "nogo evaluate")
    check_evaluation(args.agent, args.layouts, args.seed, args.spacing, args.critic_search)
    bar = ProgressBar("layouts", "layout")
    try:
        with make_executor(args.executor, args.workers, args.address) as executor:
            result = evaluate_agent(args.agent, args.layouts, args.seed, args.spacing, args.builtins, args.trust,
                                    executor, progress=bar, critic_search=args.critic_search)
    except KeyboardInterrupt:
        bar.close()
        print("\ninterrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    bar.close()
    if args.figure:
        from nogo.plots import plot_layout_scores, save_figure
        worst = sorted(result.layouts, key=lambda s: s.share())[:WORST_SHOWN]
        save_figure(plot_layout_scores(worst), args.figure)
    if args.json:
        print(json.dumps(jsonable(result.to_dict())))
        return 0
    print(f"{'layout':16} {'zones':>5} {'starts':>6} {'feasible':>8} {'agent':>8} {'steps+':>6} {'pursuit':>8} "
          f"{'steps+':>6}")
    for s in result.layouts:
        print(f"{s.name:16} {s.zones:5d} {s.starts:6d} {s.feasible:8d} {percent(s.share('agent'), 2):>7}% "
              f"{_steps(s.agent.steps_over):>6} {percent(s.share('pursuit'), 2):>7}% {_steps(s.pursuit.steps_over):>6}")
    for who in ("agent", "pursuit"):
        print(f"{who}: {percent(result.share(who), 2)} % of the vehicle-feasible starts (worst decile of the layouts "
              f"{percent(result.worst_decile(who), 2)} %), median steps over the fewest "
              f"{result.median_steps_over(who):+.0f}")
    if args.figure:
        print(f"figure written to {args.figure}")
    return 0


def _steps(over) -> str:
    return f"{median_or_nan(over):+.0f}" if over else "-"
