"""``nogo reproduce``: the whole comparison on a scenario (the paper's by default): figures, maps, report."""

from __future__ import annotations

import argparse
import dataclasses

from nogo.cli.common import (
    EXIT_INTERRUPTED,
    MAX_WORKERS,
    add_scenario_args,
    load_cli_scenario,
    single_threaded_torch,
    whole_in,
)
from nogo.errors import NogoError
from nogo.maps.executor import LocalExecutor
from nogo.report.agents import Budgets
from nogo.report.render import header, table_rows


def add_commands(sub) -> None:
    r = sub.add_parser("reproduce", help="the whole comparison (the paper's, or on --scenario): agents, maps, report")
    size = r.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="small budgets, a few minutes (default)")
    size.add_argument("--full", action="store_true", help="the paper's budgets")
    r.add_argument("--retrain", action="store_true", help="train the agents even if out/agents/ has them")
    r.add_argument("--workers", type=whole_in(1, MAX_WORKERS), help="processes for the PS map (default: all cores)")
    add_scenario_args(r, with_start=False)
    r.add_argument("--spacing", type=float, default=20.0, help="spacing of the map grids (default 20: 51 x 51 "
                                                               "over the paper's [-500, 500]^2)")
    r.add_argument("--any-layout", metavar="FILE.zip",
                   help="an agent of nogo train --agent any-layout, for the row 'DDPG any-layout' (it trains on no "
                        "layout of this scenario)")
    r.add_argument("--moving", action="store_true",
                   help="instead: every planner in closed loop against zones that move and appear, on the moving "
                        "built-ins and random threat scenarios (quick 20, full 500), against the clock")
    r.add_argument("--seed", type=whole_in(0, 2**32 - 1), default=1,
                   help="with --moving: seed of the random threat scenarios (held-out stream; default 1)")
    r.add_argument("--out", required=True, metavar="DIR")
    r.set_defaults(run=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    if args.moving:
        return _cmd_moving(args)
    from nogo.report.reproduce import reproduce  # imports matplotlib, and torch, SB3, CasADi as it runs
    budgets = dataclasses.replace(Budgets.full() if args.full else Budgets.quick(), spacing=args.spacing)
    scenario = load_cli_scenario(args)
    single_threaded_torch()
    try:
        with LocalExecutor(args.workers) as executor:
            results = reproduce(args.out, budgets, retrain=args.retrain, executor=executor, scenario=scenario,
                                any_layout=args.any_layout)
    except KeyboardInterrupt:
        print(f"\ninterrupted; run the same command to go on from what is in {args.out}/")
        return EXIT_INTERRUPTED
    print(" | ".join(header(results)))
    for row in table_rows(results):
        print(" | ".join(row))
    return 0


def _cmd_moving(args: argparse.Namespace) -> int:
    from nogo.report.moving import reproduce_moving  # imports matplotlib, and CasADi as it runs
    if args.scenario or args.retrain or args.spacing != 20.0:
        raise NogoError("--moving flies its own scenarios: leave out --scenario, --retrain and --spacing")
    try:
        results = reproduce_moving(args.out, "full" if args.full else "quick", args.seed, args.any_layout)
    except KeyboardInterrupt:
        print(f"\ninterrupted; run the same command to go on from what is in {args.out}/moving/")
        return EXIT_INTERRUPTED
    for m, r in results["planners"].items():
        print(f"{m:8} reached {100 * r['success']:.1f} %, decisions p99 {1e3 * r['decision_p99']:.2f} ms, "
              f"deadline misses {r['deadline_misses']} of {r['decisions']}")
    return 0
