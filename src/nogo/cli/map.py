"""``nogo map``: a feasibility and optimality map of any registered planner over a grid of starts."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from nogo.cli.common import (
    EXIT_INTERRUPTED,
    MAX_HEADINGS,
    MAX_WORKERS,
    ProgressBar,
    add_method_options,
    add_scenario_args,
    heading_arg,
    load_cli_scenario,
    method_options,
    percent,
    whole_in,
)
from nogo.errors import NogoError
from nogo.maps.executor import EXECUTORS, make_executor
from nogo.maps.headings import HeadingSummary, heading_folder, reference_folder, run_heading_maps, write_summary
from nogo.maps.runner import MapResult, MapSpec, run_map
from nogo.scenario import Scenario


def add_commands(sub) -> None:
    m = sub.add_parser("map", help="feasibility and optimality maps over a grid of starts (Figs. 5-6)")
    add_scenario_args(m, with_start=False)
    add_method_options(m)
    m.add_argument("--extent", type=float, default=500.0, help="grid over [-E, E]^2 (default 500)")
    m.add_argument("--spacing", type=float, default=20.0, help="grid spacing (default 20: 51 x 51)")
    m.add_argument("--center", nargs=2, type=float, default=(0.0, 0.0), metavar=("X", "Y"),
                   help="centre of the grid (default 0 0)")
    m.add_argument("--heading", type=heading_arg, metavar="goal|auto|RAD",
                   help="start heading: 'goal' (at the goal), 'auto' (along the first leg of the exact shortest "
                        "path) or radians (default: the scenario's start_heading, else goal)")
    m.add_argument("--headings", type=whole_in(1, MAX_HEADINGS), metavar="N",
                   help="map over N start headings 2 pi k / N as well as the grid, each against the step "
                        "vehicle's feasible set at that heading (folders heading_KK, vehicle/heading_KK; "
                        "headings.csv, headings.png, headings_summary.png); not with --heading")
    m.add_argument("--reference-out", metavar="DIR",
                   help="with --headings: keep the vehicle's maps at each heading here instead (default "
                        "OUT/vehicle), so that several methods' runs share them")
    m.add_argument("--executor", choices=EXECUTORS, default="local")
    m.add_argument("--workers", type=whole_in(1, MAX_WORKERS), help="processes (default: all cores)")
    m.add_argument("--address", help="Ray cluster address (with --executor ray)")
    m.add_argument("--out", required=True, metavar="DIR")
    m.set_defaults(run=_cmd_map)


def spec_from_args(args: argparse.Namespace) -> MapSpec:
    options = method_options(args)
    steps = options.pop("steps", None)
    return MapSpec(args.method, args.extent, args.spacing, args.heading, steps, options,
                   center=(float(args.center[0]), float(args.center[1])))


def write_map_figures(scenario: Scenario, result: MapResult, folder: Path) -> list[Path]:
    from nogo.plots import plot_classes, plot_feasibility, plot_gap_map, save_figure
    written = [save_figure(plot_feasibility(scenario, result), folder / "feasibility.png"),
               save_figure(plot_gap_map(scenario, result), folder / "gap.png")]
    if any(r.class_ for r in result.rows):
        written.append(save_figure(plot_classes(scenario, result), folder / "classes.png"))
    return written


def _cmd_map(args: argparse.Namespace) -> int:
    scenario = load_cli_scenario(args)
    spec = spec_from_args(args)
    folder = Path(args.out)
    if args.headings is not None:
        return _cmd_heading_maps(args, scenario, spec, folder)
    if args.reference_out is not None:
        raise NogoError("--reference-out applies to a map over --headings")
    bar = ProgressBar("map", "start")
    try:
        with make_executor(args.executor, args.workers, args.address) as executor:
            result = run_map(scenario, spec, folder, executor, progress=bar)
    except KeyboardInterrupt:
        bar.close()
        print(f"\ninterrupted; what was done is in {folder / 'map.csv'}: run the same command to resume",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    bar.close()
    figures = write_map_figures(scenario, result, folder)
    print(summary(result) + f"; written to {folder}/ (map.csv, map.npz, {', '.join(f.name for f in figures)})")
    return 0


def _cmd_heading_maps(args: argparse.Namespace, scenario: Scenario, spec: MapSpec, folder: Path) -> int:
    from nogo.plots import plot_heading_panels, plot_heading_summary, save_figure
    if args.heading is not None:
        raise NogoError("--heading: a map over --headings sets each start heading itself; use one of the two")

    def report(k: int, s: HeadingSummary) -> None:
        print(f"heading {k + 1:2d}/{args.headings} ({math.degrees(s.heading):6.1f} deg): reached {s.reached} of "
              f"{s.starts}; vehicle feasible {s.feasible}, infeasible {s.infeasible}, unknown {s.unknown}; "
              f"reached {s.share * 100:.2f} % of the feasible", flush=True)

    try:
        with make_executor(args.executor, args.workers, args.address) as executor:
            maps = run_heading_maps(scenario, spec, args.headings, folder, executor, on_map=report,
                                    reference_out=args.reference_out)
    except KeyboardInterrupt:
        print(f"\ninterrupted; every heading's map keeps its rows in {folder}: run the same command to resume",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    for k, (result, reference) in enumerate(zip(maps.maps, maps.references, strict=False)):
        write_map_figures(scenario, result, heading_folder(folder, k))
        if reference is not result:
            write_map_figures(scenario, reference, reference_folder(folder, k, args.reference_out))
    write_summary(maps, folder / "headings.csv")
    save_figure(plot_heading_panels(scenario, maps), folder / "headings.png")
    save_figure(plot_heading_summary(scenario, maps), folder / "headings_summary.png")
    print(f"{spec.method} over {args.headings} headings: {maps.reached_feasible} of the {maps.feasible} "
          f"vehicle-feasible (start, heading) pairs reached ({maps.share * 100:.2f} %); written to {folder}/ "
          "(headings.csv, headings.png, headings_summary.png, heading_KK/)")
    return 0


def summary(result: MapResult) -> str:
    gaps = sorted(r.gap for r in result.rows if r.success and math.isfinite(r.gap))
    classes = {k: sum(r.class_ == k for r in result.rows) for k in ("feasible", "infeasible", "unknown")}
    optimal = sum(r.success and r.steps == r.steps_lower_bound for r in result.rows)
    proof = (f"feasible {classes['feasible']}, infeasible (proven) {classes['infeasible']}, unknown "
             f"{classes['unknown']}; fewest steps proven for {optimal}, ") if any(r.class_ for r in result.rows) else ""
    # the gap is to what the exact_time column holds (a rollout's own vehicle's optimum is in steps, above)
    to = f" to {result.reference}"
    return (f"{result.spec.method} map of {len(result.rows)} starts: {proof}success {result.success_rate * 100:.1f} %, "
            + (f"median gap{to} {percent(gaps[len(gaps) // 2], 3)} %, worst {percent(gaps[-1], 3)} %, " if gaps else "")
            + f"{result.seconds:.2f} s")
