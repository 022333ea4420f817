"""The ``nogo map`` and ``nogo reproduce`` commands (imported by :mod:`nogo.cli`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_map_commands(sub, add_scenario_args, positive_int) -> None:
    m = sub.add_parser("map", help="feasibility and optimality maps over a grid of starts (Figs. 5-6)")
    add_scenario_args(m, with_start=False)
    m.add_argument("--method", required=True, choices=("exact", "ps", "ddpg", "td3", "sac", "pursuit"))
    m.add_argument("--agent", metavar="FILE.zip", help="the agent, for ddpg | td3 | sac")
    m.add_argument("--speed", choices=("fixed", "max"), help="PS speed model")
    m.add_argument("--extent", type=float, default=500.0, help="grid over [-E, E]^2 (default 500)")
    m.add_argument("--spacing", type=float, default=20.0, help="grid spacing (default 20: 51 x 51)")
    m.add_argument("--heading", default="goal", help="start heading: 'goal' or radians (default goal)")
    m.add_argument("--steps", type=positive_int, help="rollout length (default 2 x max_steps)")
    m.add_argument("--executor", choices=("local", "ray", "serial"), default="local")
    m.add_argument("--workers", type=positive_int, help="processes (default: all cores)")
    m.add_argument("--address", help="Ray cluster address (with --executor ray)")
    m.add_argument("--out", required=True, metavar="DIR")
    m.set_defaults(run=_cmd_map)


def spec_from_args(args: argparse.Namespace):
    from nogo.errors import NogoError
    from nogo.maps.feasibility import MapSpec
    heading = None
    if args.heading != "goal":
        try:
            heading = float(args.heading)
        except ValueError:
            raise NogoError(f"--heading must be 'goal' or a number of radians, got {args.heading!r}") from None
    if args.spacing <= 0 or args.extent <= 0:
        raise NogoError("--extent and --spacing must be positive")
    options = {}
    if args.agent:
        if args.method not in ("ddpg", "td3", "sac"):
            raise NogoError("--agent applies to --method ddpg | td3 | sac only")
        options["agent"] = args.agent
    elif args.method in ("ddpg", "td3", "sac"):
        raise NogoError(f"--method {args.method} needs --agent FILE.zip")
    if args.speed:
        if args.method != "ps":
            raise NogoError("--speed applies to --method ps only")
        options["speed"] = args.speed
    return MapSpec(args.method, args.extent, args.spacing, heading, args.steps, options)


def write_map_figures(scenario, result, folder: Path, label: str | None = None) -> list[Path]:
    from nogo.plots import plot_feasibility, plot_gap_map, save_figure
    return [save_figure(plot_feasibility(scenario, result, label), folder / "feasibility.png"),
            save_figure(plot_gap_map(scenario, result), folder / "gap.png")]


def _cmd_map(args: argparse.Namespace) -> int:
    from nogo.cli import load_cli_scenario
    from nogo.maps.executor import make_executor
    from nogo.maps.feasibility import run_map
    scenario = load_cli_scenario(args)
    spec = spec_from_args(args)
    executor = make_executor(args.executor, args.workers, args.address)
    folder = Path(args.out)
    bar = _progress_bar()
    try:
        result = run_map(scenario, spec, folder, executor, progress=bar)
    except KeyboardInterrupt:
        print(f"\ninterrupted; what was done is in {folder / 'map.csv'}: run the same command to resume",
              file=sys.stderr)
        return 130
    finally:
        bar.close()
    write_map_figures(scenario, result, folder)
    ok = [r for r in result.rows if r["success"]]
    gaps = sorted(r["gap"] for r in ok)
    print(f"{spec.method} map of {len(result.rows)} starts: success {result.success_rate * 100:.1f} %, "
          + (f"median gap {gaps[len(gaps) // 2] * 100:.3f} %, worst {gaps[-1] * 100:.3f} %, " if gaps else "")
          + f"{result.seconds:.2f} s; written to {folder}/ (map.csv, map.npz, feasibility.png, gap.png)")
    return 0


class _progress_bar:
    def __init__(self):
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit="start", desc="map", dynamic_ncols=True, file=sys.stderr)
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def add_reproduce_command(sub) -> None:
    r = sub.add_parser("reproduce", help="the whole paper on the built-in scenario: figures, maps, report")
    size = r.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="small budgets, about 10 minutes (default)")
    size.add_argument("--full", action="store_true", help="the paper's budgets")
    r.add_argument("--retrain", action="store_true", help="train the agents even if out/agents/ has them")
    r.add_argument("--workers", type=int, help="processes for the PS map (default: all cores)")
    r.add_argument("--out", required=True, metavar="DIR")
    r.set_defaults(run=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from nogo.maps.executor import LocalExecutor
    from nogo.report.reproduce import Budgets, reproduce
    budgets = Budgets.full() if args.full else Budgets.quick()
    results = reproduce(args.out, budgets, retrain=args.retrain, executor=LocalExecutor(args.workers))
    from nogo.report.render import HEADER, table_rows
    print(" | ".join(HEADER))
    for row in table_rows(results):
        print(" | ".join(row))
    return 0
