"""``nogo plan`` (one path, printed, as JSON or plotted) and ``nogo heatmap`` (the paper's Fig. 2)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

from nogo.cli.common import (
    add_method_options,
    add_scenario_args,
    heading_arg,
    image_path,
    load_cli_scenario,
    method_options,
    percent,
)
from nogo.errors import NogoError
from nogo.maps.feasibility import GOAL_HEADING
from nogo.planners import exact_length, plan
from nogo.planners.base import method
from nogo.planners.path_options import PathOptions
from nogo.result import Plan
from nogo.scenario import BUILTIN_FOLDER, Scenario, builtin_names, builtin_scenario
from nogo.shortest.oracle import exact_length_to_neighbourhood
from nogo.vehicles.step_optimum import PROOFS


def add_commands(sub) -> None:
    p = sub.add_parser("plan", help="plan one path and print (or plot) it")
    add_scenario_args(p)
    p.add_argument("--heading", type=heading_arg, metavar="goal|auto|RAD",
                   help="start heading: 'goal' (at the goal), 'auto' (along the first leg of the exact shortest "
                        "path) or radians; overrides the scenario's (default: the scenario's, else goal)")
    add_method_options(p)
    p.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    p.add_argument("--plot", metavar="IMAGE", type=image_path, help="draw the zones, start, goal and path to this file")
    p.set_defaults(run=_cmd_plan)

    c = sub.add_parser("scenarios", help="list the built-in scenarios (use one with --scenario NAME)")
    c.set_defaults(run=_cmd_scenarios)

    h = sub.add_parser("heatmap", help="draw the reward over the plane (the paper's Fig. 2, w3 = 0)")
    add_scenario_args(h, with_start=False)
    h.add_argument("--out", required=True, metavar="IMAGE", type=image_path, help="output image")
    h.set_defaults(run=_cmd_heatmap)


def _cmd_plan(args: argparse.Namespace) -> int:
    scenario = load_cli_scenario(args)
    options = method_options(args)
    target = PathOptions(**{k: options[k] for k in ("vehicle", "to") if k in options})
    if args.heading is not None:
        if args.method == "exact" and target.vehicle == "free":
            raise NogoError("--heading: the free vehicle's exact path does not depend on the start heading; "
                            "add --vehicle turn-limited, or leave --heading out")
        scenario = dataclasses.replace(scenario, start_heading=None if args.heading == GOAL_HEADING
                                       else args.heading)
    result = plan(scenario, method=args.method, **options)
    optimum = exact_length(scenario)
    stepped = method(args.method).stops_at_goal
    own_plan = None if stepped else own_optimum(scenario, target)
    own = None if own_plan is None else own_plan.length
    reference = own_reference(scenario, result)
    if args.json:
        out = result.to_dict()
        out["scenario"] = scenario.name
        out["vehicle"] = "step" if stepped else target.vehicle
        out["to"] = "neighbourhood" if stepped else target.to
        out["exact_length"] = optimum if math.isfinite(optimum) else None
        if own_plan is not None:
            out["own_exact_length"] = own if math.isfinite(own) else None
            out["own_exact_proven"] = bool(own_plan.details.get("exact", True))
        if reference is not None:
            out["vehicle_reference"] = {k: reference.details[k] for k in ("class", "steps", "steps_lower_bound")}
        print(json.dumps(out))
    else:
        print(format_plan(scenario, result, optimum, reference, target, own_plan))
    if args.plot:
        from nogo.plots import plot_plans, save_figure
        written = save_figure(plot_plans(scenario, [result]), args.plot)
        if not args.json:
            print(f"plot written to {written}")
    return 0


def own_reference(scenario: Scenario, result: Plan, **options) -> Plan | None:
    """For a rollout of the step vehicle (not the reference itself): the step vehicle's proven optimum
    (``options``: :class:`~nogo.vehicles.step_optimum.StepOptimumConfig` fields, its budgets by default)."""
    if not method(result.method).stops_at_goal or result.method == "step-optimum":
        return None
    steps = result.details.get("steps", 0)
    return plan(scenario, "step-optimum", steps=max(scenario.max_steps, steps), **options)


def own_optimum(scenario: Scenario, target: PathOptions) -> Plan | None:
    """The exact planner's path for the target's vehicle to its end (``details["exact"]``: whether it is
    proven the shortest); None for the paper's default (the exact optimum line covers it)."""
    if target.is_default:
        return None
    return plan(scenario, "exact", vehicle=target.vehicle, to=target.to)


def format_plan(scenario: Scenario, result: Plan, optimum: float, reference: Plan | None = None,
                target: PathOptions = PathOptions(), own: Plan | None = None) -> str:
    """A few aligned lines for a person: outcome, length, time, gap in travel time to the free vehicle's exact
    optimum to the goal (only for a plan that ends there), and to the optimum of the plan's own vehicle and end
    where those are not the paper's (to the neighbourhood, turn-limited; a rollout's in steps too)."""
    best_time = optimum / scenario.speed
    to_goal = not method(result.method).stops_at_goal and target.to == "goal"
    gap = (result.travel_time / best_time - 1) * 100 if math.isfinite(optimum) and result.success else math.nan
    # a plan that stops at the goal's neighbourhood is not compared with the time to the goal itself
    versus = _gap(gap) if to_goal else " (to the goal; this plan ends at its neighbourhood)"
    lines = [
        f"{result.method} plan on '{scenario.name}' from {list(scenario.start)} to {list(scenario.goal)}"
        + (f" (critic search of {result.details['critic_search']} turns)" if result.details.get("critic_search")
           else ""),
        f"  success       {'yes' if result.success else 'no'} ({result.reason})",
        f"  length        {result.length:.6f}",
        f"  travel time   {result.travel_time:.6f} s",
        f"  exact optimum {optimum:.6f} long, {best_time:.6f} s{versus}" if math.isfinite(optimum)
        else "  exact optimum none: the goal cannot be reached",
        *_own_line(scenario, result, target, own),
        *_pinned_line(scenario, result, target),
        *_agent_line(result),
        *_neighbourhood_line(scenario, result),
        *_vehicle_lines(result, reference),
        f"  compute       {result.compute_seconds * 1e3:.3f} ms",
        f"  points        {len(result.points)}",
    ]
    return "\n".join(lines)


def _pinned_line(scenario: Scenario, result: Plan, target: PathOptions) -> list[str]:
    """The free vehicle's PS with a start heading pins the first velocity's direction, which the free exact
    path (turning at once) does not: say that the gap then holds the cost of the turn."""
    if method(result.method).stops_at_goal or target.vehicle != "free" or result.method == "exact" \
            or not isinstance(scenario.start_heading, float):  # None and "auto" need no turn
        return []
    return ["  start heading pinned; the free exact path turns at once (the gap includes the turn)"]


def _gap(gap: float) -> str:
    """" (gap +x.xxxx %)", or nothing where there is no path to compare."""
    return f" (gap {percent(gap / 100, 4, sign=True)} %)" if math.isfinite(gap) else ""


def _own_line(scenario: Scenario, result: Plan, target: PathOptions, own: Plan | None) -> list[str]:
    """The exact optimum of the plan's own vehicle and end (turn-limited, or to the neighbourhood); where the
    exact planner cannot prove its path the shortest (a zone reaching into the neighbourhood, bounds that its
    path would leave), the shortest it found, so named."""
    if own is None:
        return []
    what = f"{target.vehicle} vehicle to the {target.to}"
    proven = own.details.get("exact", True)
    if not math.isfinite(own.length):
        return [f"  {what}: exact none (no clear path)" if proven else f"  {what}: none found (not proven none)"]
    gap = (result.length / own.length - 1) * 100 if result.success else math.nan
    label = "exact" if proven else "shortest found (not proven)"
    return [f"  {what}: {label} {own.length:.6f} long, {own.length / scenario.speed:.6f} s{_gap(gap)}"]


def _agent_line(result: Plan) -> list[str]:
    """For an agent's rollout refined by PS: the rollout itself, its outcome and time."""
    d = result.details
    if "agent_points" not in d:
        return []
    outcome = f"{d['agent_steps']} steps, {d['agent_travel_time']:.6f} s" if d["agent_success"] else d["agent_reason"]
    return [f"  agent rollout {outcome} (the initial guess; {d['agent_compute_seconds'] * 1e3:.3f} ms)"]


def _neighbourhood_line(scenario: Scenario, result: Plan) -> list[str]:
    """For a rollout (it stops at the goal's neighbourhood): the fair reference, the exact optimum to it."""
    if not method(result.method).stops_at_goal:
        return []
    best = exact_length_to_neighbourhood(scenario) / scenario.speed
    gap = (result.travel_time / best - 1) * 100 if result.success and best > 0 else math.nan
    return [f"  free vehicle to the neighbourhood (r = {scenario.goal_radius:g}): exact {best:.6f} s{_gap(gap)}"]


def _vehicle_lines(result: Plan, reference: Plan | None) -> list[str]:
    """The rollout against its own vehicle's optimum (the step vehicle's fewest steps, proven where closed)."""
    d = result.details
    if result.method == "step-optimum":
        bound = d["steps_lower_bound"]
        if d["class"] != "feasible":
            return [f"  step vehicle  {d['class']}" + (f" (proven: {PROOFS[d['proof']]})"
                                                        if d["class"] == "infeasible" else "")]
        proof = "optimal (proven)" if d["steps"] == bound else f"at least {bound} proven"
        return [f"  step vehicle  {d['steps']} steps, {proof}"]
    if reference is None:
        return []
    r = reference.details
    if r["class"] != "feasible":
        return [f"  step vehicle  {r['class']} from this start"]
    closed = r["steps"] == r["steps_lower_bound"]
    best = f"{r['steps']} steps" + (" (proven)" if closed else f" (at least {r['steps_lower_bound']} proven)")
    if not result.success:
        return [f"  step vehicle  optimum {best}"]
    if d["steps"] <= r["steps_lower_bound"]:
        verdict = "optimal (proven)"
    else:
        extra = d["steps"] - (r["steps"] if closed else r["steps_lower_bound"])
        verdict = ("" if closed else "at most ") + f"+{extra} step{'' if extra == 1 else 's'}"
    return [f"  step vehicle  this path {d['steps']} steps, optimum {best}: {verdict}"]


def _cmd_scenarios(args: argparse.Namespace) -> int:
    for name in builtin_names():
        s = builtin_scenario(name)
        print(f"{name:12} {len(s.zones)} zone{'s' if len(s.zones) > 1 else ' '}  start {list(s.start)}  "
              f"goal {list(s.goal)}  exact {exact_length(s):.3f}  {BUILTIN_FOLDER / (name + '.toml')}")
    return 0


def _cmd_heatmap(args: argparse.Namespace) -> int:
    from nogo.plots import plot_reward_heatmap, save_figure
    scenario = load_cli_scenario(args)
    written = save_figure(plot_reward_heatmap(scenario), args.out)
    print(f"heat map written to {written}")
    return 0
