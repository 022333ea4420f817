"""The ``nogo`` command line: a thin layer over the library. Bad input: one line on stderr, exit code 2."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Sequence

from nogo.errors import NogoError
from nogo.plan import Plan
from nogo.planners import PLANNERS, exact_length, plan
from nogo.scenario import Scenario, builtin_scenario, load_scenario

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (and exit code 2)."""

    def error(self, message: str):
        print(f"nogo: error: {message} (see 'nogo --help')", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="nogo", description="Plan paths around circular no-go zones; compare RL and "
                                              "optimal control.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("plan", help="plan one path and print (or plot) it")
    _add_scenario_args(p)
    p.add_argument("--method", default="exact", choices=sorted(PLANNERS), help="planner (default: exact)")
    ps = p.add_argument_group("pseudo-spectral options (--method ps)")
    ps.add_argument("--speed", choices=("fixed", "max"), help="speed model: |V| = speed, or |V| <= speed")
    ps.add_argument("--intervals", type=_positive_int, metavar="N", help="mesh intervals (default 4)")
    ps.add_argument("--nodes", type=_positive_int, metavar="K", help="LGL nodes per interval (default 8)")
    ps.add_argument("--init", choices=("exact", "straight"), help="initial guess (default exact)")
    rl = p.add_argument_group("agent options (--method ddpg | td3 | sac)")
    rl.add_argument("--agent", metavar="FILE.zip", help="a trained agent (nogo train)")
    rl.add_argument("--steps", type=_positive_int, metavar="N", help="rollout length (default: max_steps)")
    rl.add_argument("--force", action="store_true", help="use an agent trained on another scenario")
    p.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    p.add_argument("--plot", metavar="PNG", help="draw the zones, start, goal and path to this file")
    p.set_defaults(run=_cmd_plan)

    from nogo.map_cli import add_map_commands, add_reproduce_command
    from nogo.train_cli import add_train_commands
    add_train_commands(sub, _add_scenario_args, _positive_int)
    add_map_commands(sub, _add_scenario_args, _positive_int)
    add_reproduce_command(sub)

    h = sub.add_parser("heatmap", help="draw the reward over the plane (the paper's Fig. 2, w3 = 0)")
    _add_scenario_args(h, with_start=False)
    h.add_argument("--out", required=True, metavar="PNG", help="output image")
    h.set_defaults(run=_cmd_heatmap)
    return parser


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


METHOD_OPTIONS = {
    ("ps",): {"speed": "speed", "intervals": "n_intervals", "nodes": "n_nodes", "init": "init"},
    ("ddpg", "td3", "sac"): {"agent": "agent", "steps": "steps", "force": "force"},
}
"""Per family of methods: CLI flag -> planner option."""


def planner_options(args: argparse.Namespace) -> dict:
    """Planner options from the flags; a method's flags given to another method are an error."""
    options = {}
    for methods, flags in METHOD_OPTIONS.items():
        given = {f: getattr(args, f) for f in flags if getattr(args, f, None) not in (None, False)}
        if given and args.method not in methods:
            raise NogoError(f"--{next(iter(given))} applies to --method {' | '.join(methods)} only")
        if args.method in methods:
            options.update({flags[f]: v for f, v in given.items()})
    return options


def _add_scenario_args(p: argparse.ArgumentParser, with_start: bool = True) -> None:
    p.add_argument("--scenario", metavar="FILE.toml", help="scenario file (default: the built-in 'paper')")
    if with_start:
        p.add_argument("--start", nargs=2, type=float, metavar=("X", "Y"), help="override the start")


def load_cli_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario named on the command line, with ``--start`` applied."""
    scenario = load_scenario(args.scenario) if args.scenario else builtin_scenario("paper")
    start = getattr(args, "start", None)
    return scenario.with_start(*start) if start else scenario


def _cmd_plan(args: argparse.Namespace) -> int:
    scenario = load_cli_scenario(args)
    result = plan(scenario, method=args.method, **planner_options(args))
    optimum = exact_length(scenario)
    if args.json:
        out = result.to_dict()
        out["scenario"] = scenario.name
        out["exact_length"] = optimum if math.isfinite(optimum) else None
        print(json.dumps(out))
    else:
        print(format_plan(scenario, result, optimum))
    if args.plot:
        from nogo.plots import plot_plans, save_figure
        save_figure(plot_plans(scenario, [result]), args.plot)
        if not args.json:
            print(f"plot written to {args.plot}")
    return 0


def format_plan(scenario: Scenario, result: Plan, optimum: float) -> str:
    """A few aligned lines for a person: outcome, length, time, gap in travel time to the exact optimum."""
    best_time = optimum / scenario.speed
    gap = (result.travel_time / best_time - 1) * 100 if math.isfinite(optimum) and result.success else math.nan
    lines = [
        f"{result.method} plan on '{scenario.name}' from {list(scenario.start)} to {list(scenario.goal)}",
        f"  success       {'yes' if result.success else 'no'} ({result.reason})",
        f"  length        {result.length:.6f}",
        f"  travel time   {result.travel_time:.6f} s",
        f"  exact optimum {optimum:.6f} long, {best_time:.6f} s (gap {gap:+.4f} %)" if math.isfinite(optimum)
        else "  exact optimum none: the goal cannot be reached",
        *_neighbourhood_line(scenario, result),
        f"  compute       {result.compute_seconds * 1e3:.3f} ms",
        f"  points        {len(result.points)}",
    ]
    return "\n".join(lines)


def _neighbourhood_line(scenario: Scenario, result: Plan) -> list[str]:
    """For a rollout (it stops at the goal's neighbourhood): the fair reference, the exact optimum to it."""
    if "time_to_neighbourhood" not in result.details and result.method != "pursuit":
        return []
    from nogo.planners.exact import exact_length_to_neighbourhood
    best = exact_length_to_neighbourhood(scenario) / scenario.speed
    gap = (result.travel_time / best - 1) * 100 if result.success and best > 0 else math.nan
    return [f"  to the neighbourhood (r = {scenario.goal_radius:g}): exact {best:.6f} s (gap {gap:+.4f} %)"]


def _cmd_heatmap(args: argparse.Namespace) -> int:
    from nogo.plots import plot_reward_heatmap, save_figure
    scenario = load_cli_scenario(args)
    save_figure(plot_reward_heatmap(scenario), args.out)
    print(f"heat map written to {args.out}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``nogo`` command."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except NogoError as exc:
        print(f"nogo: error: {exc}", file=sys.stderr)
    except BrokenPipeError:  # the reader (e.g. head) went away: nothing left to say
        return 0
    except OSError as exc:
        print(f"nogo: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
