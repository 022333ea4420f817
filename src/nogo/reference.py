"""The one reference rule: which optimum a plan is held to, and its gap to it.

A plan is held to the optimum of the vehicle it drives, to the end it goes to (:func:`own_reference`): a path
of the free or turn-limited vehicle to that vehicle's exact route; a rollout of the step vehicle to its fewest
steps. Beside it every plan is compared with the free vehicle's exact time to the same end
(:func:`free_reference`), the figure the paper's optimum is. The CLI, the maps and the report all ask here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from nogo.planners.base import method as registered
from nogo.planners.base import plan
from nogo.result import Plan
from nogo.scenario import Scenario, replace_unchecked
from nogo.shortest.oracle import exact_length, exact_length_to_neighbourhood
from nogo.vehicles import Reference, vehicle


def own_reference(scenario: Scenario, method: str, options: dict[str, Any] | None = None, starts=None,
                  headings=None, **vehicle_options) -> list[Reference]:
    """Each start's optimum of the vehicle that ``method`` with ``options`` drives, to the end its plans go to
    (``starts``: (N, 2), the scenario's start by default; ``headings``: each start's, None for the scenario's
    rule; ``vehicle_options``: the reference's own, the step optimum's budgets say)."""
    name, to = registered(method).drives(options)
    return vehicle(name).references(scenario, _starts(scenario, starts), headings, to, **vehicle_options)


def free_reference(scenario: Scenario, method: str, options: dict[str, Any] | None = None,
                   starts=None) -> list[Reference]:
    """Each start's free-vehicle exact optimum to the end the plans of ``method`` go to (a rollout: the
    neighbourhood)."""
    _, to = registered(method).drives(options)
    return vehicle("free").references(scenario, _starts(scenario, starts), None, to)


def _starts(scenario: Scenario, starts) -> np.ndarray:
    """The starts (N, 2) a reference is asked of: the scenario's own by default."""
    return np.array([scenario.start] if starts is None else starts, dtype=float).reshape(-1, 2)


def gap(time: float, reference: float) -> float:
    """``time / reference - 1``: how much longer a plan takes than its reference; nan where either is not a
    finite time (a failed plan, an unreachable end); 0 for a plan that takes no time where none is needed (a
    start at its end)."""
    if not (math.isfinite(time) and math.isfinite(reference)):
        return math.nan
    if reference <= 0:
        return 0.0 if time <= reference else math.nan
    return time / reference - 1


def reference_label(method: str, options: dict[str, Any] | None = None) -> str:
    """What the maps' ``exact_time`` column of ``method`` holds, for a person."""
    name, to = registered(method).drives(options)
    if name == "step":
        return "the free vehicle's exact time to the neighbourhood"
    return f"the {name} vehicle's exact time to the {to}"


@dataclass(frozen=True)
class FullInformation:
    """The free vehicle's full-information reference where zones move or appear (everything known from the
    start): PS with time-varying path constraints (:func:`full_information`), and a proven lower bound."""

    plan: Plan
    """The PS path, judged against the zones' motion; a failed result where PS found none."""
    lower_bound: float
    """The free vehicle's exact time with only the zones that stand still from the start (fewer constraints, so
    no path is faster); inf where even that is unreachable."""

    @property
    def time(self) -> float:
        """The reference's arrival time (nan where PS failed)."""
        return self.plan.travel_time if self.plan.success else math.nan

    @property
    def bound_gap(self) -> float:
        """How far the reference can be from the true optimum at most: ``time / lower_bound - 1``."""
        return gap(self.time, self.lower_bound)


def full_information(scenario: Scenario, **ps_options) -> FullInformation:
    """The full-information reference of a scenario whose zones move or appear: PS (no exact planner: it
    knows only zones that stand still) with each node clear of each zone where it is at the node's time,
    verified between the nodes against the zones' motion by the judge; and the lower bound beside it."""
    path = plan(scenario, "ps", **ps_options)
    return FullInformation(path, static_lower_bound(scenario, ps_options.get("to", "goal")))


def static_lower_bound(scenario: Scenario, to: str = "goal") -> float:
    """The free vehicle's exact time to the goal (``to="neighbourhood"``: to its neighbourhood) round the zones
    that stand still from the start only (the straight line where there are none)."""
    still = tuple(z for z in scenario.zones if not z.dynamic)
    if not still:
        short = scenario.goal_radius if to == "neighbourhood" else 0.0
        return max(math.dist(scenario.start, scenario.goal) - short, 0.0) / scenario.speed
    relaxed = replace_unchecked(scenario, zones=still)
    length = exact_length_to_neighbourhood(relaxed) if to == "neighbourhood" else exact_length(relaxed)
    return length / scenario.speed
