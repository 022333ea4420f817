"""``nogo reproduce``: the whole paper on the built-in scenario, its figures, maps and report."""

from __future__ import annotations

import argparse

from nogo.cli.common import EXIT_INTERRUPTED, positive_int, single_threaded_torch
from nogo.maps.executor import LocalExecutor
from nogo.report.render import HEADER, table_rows


def add_commands(sub) -> None:
    r = sub.add_parser("reproduce", help="the whole paper on the built-in scenario: figures, maps, report")
    size = r.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="small budgets, a few minutes (default)")
    size.add_argument("--full", action="store_true", help="the paper's budgets")
    r.add_argument("--retrain", action="store_true", help="train the agents even if out/agents/ has them")
    r.add_argument("--workers", type=positive_int, help="processes for the PS map (default: all cores)")
    r.add_argument("--out", required=True, metavar="DIR")
    r.set_defaults(run=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from nogo.report.reproduce import Budgets, reproduce  # imports matplotlib, and torch, SB3, CasADi as it runs
    budgets = Budgets.full() if args.full else Budgets.quick()
    single_threaded_torch()
    try:
        with LocalExecutor(args.workers) as executor:
            results = reproduce(args.out, budgets, retrain=args.retrain, executor=executor)
    except KeyboardInterrupt:
        print(f"\ninterrupted; run the same command to go on from what is in {args.out}/")
        return EXIT_INTERRUPTED
    print(" | ".join(HEADER))
    for row in table_rows(results):
        print(" | ".join(row))
    return 0
