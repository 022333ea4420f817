"""``nogo simulate``: any planner in closed loop against zones that move and appear, against the clock
(:mod:`nogo.simulation`), on one scenario or many."""

from __future__ import annotations

import argparse
import json
import math
import sys

from nogo.cli.common import (
    EXIT_INTERRUPTED,
    MAX_WORKERS,
    ProgressBar,
    add_method_options,
    add_scenario_args,
    image_path,
    load_cli_scenario,
    method_options,
    percent,
    whole_in,
)
from nogo.errors import NogoError
from nogo.layouts import HELD_OUT
from nogo.maps.executor import EXECUTORS, make_executor
from nogo.result import jsonable
from nogo.scenario import builtin_names, builtin_scenario
from nogo.simulation.batch import fly, fly_many, summarise
from nogo.simulation.deciders import Decider
from nogo.simulation.loop import VEHICLES, SimulationConfig
from nogo.threats import MAX_SCENARIOS, random_threats

SET_BY_SIMULATE = ("vehicle", "steps")
"""Planner options the command sets itself: a path planner plans for the free vehicle (whichever vehicle flies
its path, within its own turn limit), and a rollout planner decides one step at a time."""


def add_commands(sub) -> None:
    s = sub.add_parser("simulate", help="a planner in closed loop against zones that move and appear: each "
                                        "control period it sees what is known by then, and its compute is "
                                        "charged against the period")
    add_scenario_args(s)
    add_method_options(s, exclude=SET_BY_SIMULATE)
    s.add_argument("--vehicle", dest="flown", choices=VEHICLES, default="step",
                   help="step: the paper's step vehicle (default); turn-limited: the continuous one")
    s.add_argument("--periods", type=whole_in(1, 20_000), metavar="N",
                   help="control periods before a run ends unreached (default: 3 times the straight line's)")
    s.add_argument("--no-deadline", action="store_true",
                   help="every decision in time, however long it takes (the planner's paths without the clock)")
    s.add_argument("--threats", type=whole_in(1, MAX_SCENARIOS), metavar="N",
                   help="N random threat scenarios of --seed (held-out stream) instead of --scenario")
    s.add_argument("--seed", type=whole_in(0, 2**32 - 1), default=0, help="seed of --threats (default 0)")
    s.add_argument("--builtins", action="store_true", help="every moving built-in scenario instead of --scenario")
    s.add_argument("--reference", action="store_true",
                   help="beside each run, the full-information optimum (PS knowing every zone's motion)")
    s.add_argument("--json", action="store_true", help="the run (or runs and their summary) as JSON")
    s.add_argument("--figure", type=image_path, metavar="IMAGE", help="a filmstrip of the run (one scenario)")
    s.add_argument("--executor", choices=EXECUTORS, default="serial",
                   help="where many scenarios run (default serial: deadlines are charged per run, and runs "
                        "beside each other on shared cores take longer)")
    s.add_argument("--workers", type=whole_in(1, MAX_WORKERS), help="processes (default: all cores)")
    s.add_argument("--address", help="Ray cluster address (with --executor ray)")
    s.set_defaults(run=_cmd_simulate)


def _config(args: argparse.Namespace) -> tuple[SimulationConfig, dict]:
    options = method_options(args, exclude=SET_BY_SIMULATE)
    return SimulationConfig(args.flown, args.periods, not args.no_deadline), options


def _cmd_simulate(args: argparse.Namespace) -> int:
    config, options = _config(args)
    if args.threats or args.builtins:
        if args.scenario or args.start or args.figure:
            raise NogoError("--threats/--builtins run many scenarios: leave out --scenario, --start and --figure")
        first = random_threats(1, args.seed, HELD_OUT)[0] if args.threats else builtin_scenario("patrol")
        Decider(args.method, options, first)  # the planner and its options refused before any work
        drawing = ProgressBar("scenarios drawn", "scenario")
        scenarios = (random_threats(args.threats, args.seed, HELD_OUT, progress=drawing) if args.threats else [])
        drawing.close()
        scenarios += [builtin_scenario(n) for n in builtin_names(moving=True)] if args.builtins else []
        return _many(args, scenarios, config, options)
    scenario = load_cli_scenario(args)
    flight = fly(scenario, args.method, options, config, args.reference)
    if args.figure:
        from nogo.plots import plot_filmstrip, save_figure
        save_figure(plot_filmstrip(scenario, [flight.run]), args.figure)
    if args.json:
        print(json.dumps(jsonable(flight.to_dict())))
        return 0
    print(_line(flight))
    if args.figure:
        print(f"figure written to {args.figure}")
    return 0


def _many(args: argparse.Namespace, scenarios, config: SimulationConfig, options: dict) -> int:
    bar = ProgressBar("runs", "run")
    try:
        with make_executor(args.executor, args.workers, args.address) as executor:
            flights = fly_many(scenarios, args.method, options, config, args.reference, executor, progress=bar)
    except KeyboardInterrupt:
        bar.close()
        print("\ninterrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    bar.close()
    summary = summarise(flights)
    if args.json:
        print(json.dumps(jsonable({"runs": [f.to_dict() for f in flights], "summary": summary.to_dict()})))
        return 0
    for f in flights:
        print(_line(f))
    over = "of those the full-information optimum reaches" if args.reference else "of the scenarios"
    print(f"{args.method}: reached {summary.reached} "
          f"{over} ({summary.solvable}): {percent(summary.success, 1)} %; arrival over the optimum, median "
          f"{_signed(summary.arrival_gap_median)}; decisions median {_ms(summary.decision_median)}, p99 "
          f"{_ms(summary.decision_p99)}, max {_ms(summary.decision_max)}; deadline misses "
          f"{summary.deadline_misses} of {summary.decisions}")
    return 0


def _line(f) -> str:
    r, d = f.run, f.run.decision_summary()
    outcome = f"reached in {r.arrival_time:.3f} s" if r.success else r.reason
    ref = "" if f.reference is None else f"  optimum {f.reference.time:.3f} s ({_signed(f.arrival_gap)})"
    return (f"{r.scenario:18} {r.method:8} {outcome:22}{ref}  decisions {len(r.decision_seconds)}: median "
            f"{_ms(d['median'])}, p99 {_ms(d['p99'])}, max {_ms(d['max'])}; deadline misses {r.deadline_misses}")


def _ms(seconds: float) -> str:
    return "-" if not math.isfinite(seconds) else f"{1e3 * seconds:.2f} ms"


def _signed(fraction: float) -> str:
    return "-" if not math.isfinite(fraction) else f"{percent(fraction, 2, sign=True)} %"
