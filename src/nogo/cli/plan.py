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
from nogo.maps.runner import GOAL_HEADING
from nogo.planners import exact_length, plan
from nogo.planners.base import STEP_OPTIMUM, method
from nogo.reference import free_reference, gap, own_reference, static_lower_bound
from nogo.result import Plan
from nogo.scenario import Scenario, builtin_names, builtin_path, builtin_scenario
from nogo.vehicles import Reference, vehicle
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
    if args.heading is not None:
        if args.method == "exact" and not vehicle(method(args.method).drives(options)[0]).pins_heading:
            raise NogoError("--heading: the free vehicle's exact path does not depend on the start heading; "
                            "add --vehicle turn-limited, or leave --heading out")
        scenario = dataclasses.replace(scenario, start_heading=None if args.heading == GOAL_HEADING
                                       else args.heading)
    result = plan(scenario, method=args.method, **options)
    optimum = exact_length(scenario)
    refs = references(scenario, result, options)
    if args.json:
        out = result.to_dict()
        out["scenario"] = scenario.name
        out["vehicle"], out["to"] = method(args.method).drives(options)
        out["exact_length"] = optimum if math.isfinite(optimum) else None
        if any(z.dynamic for z in scenario.zones):  # no exact optimum where zones move: the bound instead
            out["exact_length"], out["lower_bound_time"] = None, static_lower_bound(scenario)
        if refs.own is not None:
            out["own_exact_length"] = refs.own.length if math.isfinite(refs.own.length) else None
            out["own_exact_proven"] = refs.own.proven
        if refs.steps is not None:
            r = refs.steps
            out["vehicle_reference"] = {"class": r.cls, "steps": r.steps, "steps_lower_bound": r.steps_lower_bound}
        print(json.dumps(out))
    else:
        print(format_plan(scenario, result, optimum, refs))
    if args.plot:
        from nogo.plots import plot_plans, save_figure
        written = save_figure(plot_plans(scenario, [result]), args.plot)
        if not args.json:
            print(f"plot written to {written}")
    return 0


@dataclasses.dataclass(frozen=True)
class PlanReferences:
    """What one plan is set beside (:mod:`nogo.reference`): its own vehicle's optimum where that is not the
    free vehicle's to the goal (a path to the neighbourhood, or turn-limited), the step vehicle's fewest steps
    for a rollout, and the free vehicle's exact optimum to the neighbourhood a rollout stops at."""

    own: Reference | None = None
    steps: Reference | None = None
    neighbourhood: Reference | None = None


def references(scenario: Scenario, result: Plan, options: dict, **step_options) -> PlanReferences:
    """The references of a plan of ``result.method`` with ``options`` (``step_options``: the step optimum's
    budgets; it plans as many steps as the rollout took, at least the scenario's ``max_steps``)."""
    m = method(result.method)
    if not m.stops_at_goal:
        own = None if m.drives(options) == ("free", "goal") else own_reference(scenario, result.method, options)[0]
        return PlanReferences(own=own)
    neighbourhood = free_reference(scenario, result.method, options)[0]
    if result.method == STEP_OPTIMUM:
        return PlanReferences(neighbourhood=neighbourhood)
    steps = max(scenario.max_steps, result.details.get("steps", 0))
    own = own_reference(scenario, result.method, options, steps=steps, **step_options)[0]
    return PlanReferences(steps=own, neighbourhood=neighbourhood)


def format_plan(scenario: Scenario, result: Plan, optimum: float, refs: PlanReferences = PlanReferences()) -> str:
    """A few aligned lines for a person: outcome, length, time, gap in travel time to the free vehicle's exact
    optimum to the goal (only for a plan that ends there), and to the optimum of the plan's own vehicle and end
    where those are not the paper's (to the neighbourhood, turn-limited; a rollout's in steps too)."""
    best_time = optimum / scenario.speed
    m = method(result.method)
    to_goal = not m.stops_at_goal and (refs.own is None or refs.own.to == "goal")
    # a plan that stops at the goal's neighbourhood is not compared with the time to the goal itself
    versus = _gap(gap(result.travel_time, best_time)) if to_goal else \
        " (to the goal; this plan ends at its neighbourhood)"
    lines = [
        f"{result.method} plan on '{scenario.name}' from {list(scenario.start)} to {list(scenario.goal)}"
        + (f" (critic search of {result.details['critic_search']} turns)" if result.details.get("critic_search")
           else ""),
        f"  success       {'yes' if result.success else 'no'} ({result.reason})",
        f"  length        {result.length:.6f}",
        f"  travel time   {result.travel_time:.6f} s",
        *(_moving_line(scenario) if any(z.dynamic for z in scenario.zones) else [
            f"  exact optimum {optimum:.6f} long, {best_time:.6f} s{versus}" if math.isfinite(optimum)
            else "  exact optimum none: the goal cannot be reached"]),
        *_own_line(scenario, result, refs.own),
        *_pinned_line(scenario, result, refs.own),
        *_agent_line(result),
        *_neighbourhood_line(scenario, result, refs.neighbourhood),
        *_vehicle_lines(result, refs.steps),
        f"  compute       {result.compute_seconds * 1e3:.3f} ms",
        f"  points        {len(result.points)}",
    ]
    return "\n".join(lines)


def _moving_line(scenario: Scenario) -> list[str]:
    """Where zones move or appear there is no exact optimum: the proven lower bound, and where to look further."""
    bound = static_lower_bound(scenario)
    return [f"  lower bound   {bound:.6f} s (the exact optimum without the zones that move or appear; the "
            "full-information optimum: nogo simulate --reference)"]


def _pinned_line(scenario: Scenario, result: Plan, own: Reference | None) -> list[str]:
    """The free vehicle's PS with a start heading pins the first velocity's direction, which the free exact
    path (turning at once) does not: say that the gap then holds the cost of the turn."""
    if method(result.method).stops_at_goal or (own is not None and vehicle(own.vehicle).pins_heading) \
            or result.method == "exact" or not isinstance(scenario.start_heading, float):  # None, "auto": no turn
        return []
    return ["  start heading pinned; the free exact path turns at once (the gap includes the turn)"]


def _gap(value: float) -> str:
    """" (gap +x.xxxx %)", or nothing where there is no path to compare."""
    return f" (gap {percent(value, 4, sign=True)} %)" if math.isfinite(value) else ""


def _own_line(scenario: Scenario, result: Plan, own: Reference | None) -> list[str]:
    """The exact optimum of the plan's own vehicle and end (turn-limited, or to the neighbourhood); where the
    exact planner cannot prove its path the shortest (a zone reaching into the neighbourhood, bounds that its
    path would leave), the shortest it found, so named."""
    if own is None:
        return []
    what = f"{own.vehicle} vehicle to the {own.to}"
    if not math.isfinite(own.length):
        return [f"  {what}: exact none (no clear path)" if own.proven else f"  {what}: none found (not proven none)"]
    value = gap(result.length, own.length) if result.success else math.nan
    label = "exact" if own.proven else "shortest found (not proven)"
    return [f"  {what}: {label} {own.length:.6f} long, {own.time:.6f} s{_gap(value)}"]


def _agent_line(result: Plan) -> list[str]:
    """For an agent's rollout refined by PS: the rollout itself, its outcome and time."""
    d = result.details
    if "agent_points" not in d:
        return []
    outcome = f"{d['agent_steps']} steps, {d['agent_travel_time']:.6f} s" if d["agent_success"] else d["agent_reason"]
    return [f"  agent rollout {outcome} (the initial guess; {d['agent_compute_seconds'] * 1e3:.3f} ms)"]


def _neighbourhood_line(scenario: Scenario, result: Plan, neighbourhood: Reference | None) -> list[str]:
    """For a rollout (it stops at the goal's neighbourhood): the fair reference, the exact optimum to it."""
    if neighbourhood is None:
        return []
    value = gap(result.travel_time, neighbourhood.time) if result.success else math.nan
    return [f"  free vehicle to the neighbourhood (r = {scenario.goal_radius:g}): exact {neighbourhood.time:.6f} s"
            f"{_gap(value)}"]


def _vehicle_lines(result: Plan, reference: Reference | None) -> list[str]:
    """The rollout against its own vehicle's optimum (the step vehicle's fewest steps, proven where closed)."""
    d = result.details
    if result.method == STEP_OPTIMUM:
        bound = d["steps_lower_bound"]
        if d["class"] != "feasible":
            return [f"  step vehicle  {d['class']}" + (f" (proven: {PROOFS[d['proof']]})"
                                                        if d["class"] == "infeasible" else "")]
        proof = "optimal (proven)" if d["steps"] == bound else f"at least {bound} proven"
        return [f"  step vehicle  {d['steps']} steps, {proof}"]
    if reference is None:
        return []
    if reference.cls != "feasible":
        return [f"  step vehicle  {reference.cls} from this start"]
    lower = reference.steps_lower_bound
    closed = reference.steps == lower
    best = f"{reference.steps} steps" + (" (proven)" if closed else f" (at least {lower} proven)")
    if not result.success:
        return [f"  step vehicle  optimum {best}"]
    if d["steps"] <= lower:
        verdict = "optimal (proven)"
    else:
        extra = d["steps"] - (reference.steps if closed else lower)
        verdict = ("" if closed else "at most ") + f"+{extra} step{'' if extra == 1 else 's'}"
    return [f"  step vehicle  this path {d['steps']} steps, optimum {best}: {verdict}"]


def _cmd_scenarios(args: argparse.Namespace) -> int:
    for name in builtin_names() + builtin_names(moving=True):
        s = builtin_scenario(name)
        moving = sum(z.dynamic for z in s.zones)
        known = f"{moving} moving or later" if moving else f"exact {exact_length(s):.3f}"
        print(f"{name:12} {len(s.zones)} zone{'s' if len(s.zones) > 1 else ' '}  start {list(s.start)}  "
              f"goal {list(s.goal)}  {known}  {builtin_path(name)}")
    return 0


def _cmd_heatmap(args: argparse.Namespace) -> int:
    from nogo.plots import plot_reward_heatmap, save_figure
    scenario = load_cli_scenario(args)
    written = save_figure(plot_reward_heatmap(scenario), args.out)
    print(f"heat map written to {written}")
    return 0
