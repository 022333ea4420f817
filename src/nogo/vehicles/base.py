"""What a vehicle is to the rest of nogo, the one registry of vehicles, and the optimum a plan is held to.

A vehicle owns what callers would otherwise branch on by name: the scenario as it plans in it (its speed), its
turn limit (the PS transcription's curvature rows), whether the start heading is given, the checks a scenario
must pass for it, its exact route, and the optimum of each start (:class:`Reference`). Adding one is a class
and one :func:`register_vehicle` line; the planners, maps, the CLI and the report ask it, not its name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from nogo.errors import NogoError
from nogo.result import at_goal
from nogo.scenario import Scenario, with_start_unchecked
from nogo.shortest.routes import Route

ENDS = ("goal", "neighbourhood")
"""Where a path ends: at the goal, or on entering its neighbourhood (the disc of ``goal_radius``)."""


@dataclass(frozen=True)
class Reference:
    """One start's optimum of the vehicle that drives a plan, to the end the plan goes to."""

    vehicle: str
    to: Literal["goal", "neighbourhood"]
    time: float
    """Travel time of the optimum, seconds; inf where the end cannot be reached, nan where it is not known."""
    length: float
    """Its length, length units (inf, nan as ``time``)."""
    proven: bool
    """Whether ``time`` is proven the least (an exact route; fewest steps that meet their lower bound)."""
    steps: int | None = None
    """A rollout vehicle's fewest steps found (None for a continuous path, or where none was found)."""
    steps_lower_bound: int | None = None
    """A rollout vehicle's proven least number of steps."""
    cls: str | None = None
    """A rollout vehicle's class of the start: ``feasible``, ``infeasible`` or ``unknown``."""

    @property
    def label(self) -> str:
        """What it is, for a person: ``free vehicle to the goal (exact)``."""
        how = "exact" if self.steps is None else "fewest steps"
        return f"{self.vehicle} vehicle to the {self.to} ({how}{'' if self.proven else ', not proven'})"


class Vehicle:
    """A vehicle: a continuous one planned whole (``kind = "path"``), or one driven a step at a time whose plans
    are rollouts (``kind = "rollout"``). Subclasses set the class attributes and override what applies."""

    name: str = ""
    kind: Literal["path", "rollout"] = "path"
    summary: str = ""
    """One line for a person (the report's and the CLI's description)."""
    pins_heading: bool = False
    """Whether the start heading is given (the vehicle starts along it), rather than free."""
    limits_turns: bool = False
    """Whether its curvature is bounded (:meth:`turn_radius`): PS then adds the curvature rows and verifies them."""

    def on(self, scenario: Scenario) -> Scenario:
        """The scenario as this vehicle plans in it (its own speed, say); the scenario itself by default."""
        return scenario

    def turn_radius(self, scenario: Scenario) -> float | None:
        """Its least turn radius on ``scenario`` (None: turns are free)."""
        return None

    def check(self, scenario: Scenario) -> None:
        """Refuse, naming the field, a scenario this vehicle cannot be planned on."""

    def route(self, scenario: Scenario, heading: float | None, to: str) -> tuple[Route | None, bool]:
        """Its exact route from the scenario's start (headed ``heading``, where it pins one) to ``to``, and
        whether it is proven the shortest; (None, True) where none exists, (None, False) where none was found."""
        raise NogoError(f"the {self.name} vehicle has no exact route: its plans are {self.kind}s")

    def references(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None, to: str,
                   **options) -> list[Reference]:
        """Each start's optimum to ``to`` (``headings``: each start's heading, where it pins one; None: the
        scenario's rule). A path vehicle: the length of its exact route over its speed."""
        from_route = []
        s = self.on(scenario)
        for i, start in enumerate(np.atleast_2d(np.asarray(starts, dtype=float))):
            heading = None if headings is None else float(headings[i])
            if at_goal(s, [start])[0]:  # there already, whatever the heading
                from_route.append(Reference(self.name, to, 0.0, 0.0, True))
                continue
            at = with_start_unchecked(s, start, s.start_heading if heading is None else heading)
            route, exact = self.route(at, heading, to)
            length = (math.inf if exact else math.nan) if route is None else float(route.length)
            from_route.append(Reference(self.name, to, length / s.speed, length, exact))
        return from_route


VEHICLES: dict[str, Vehicle] = {}
"""Every vehicle by name, in the order registered."""


def register_vehicle(vehicle: Vehicle) -> Vehicle:
    """Add ``vehicle`` to the registry (the planners' ``vehicle`` option then accepts its name)."""
    if not vehicle.name or vehicle.kind not in ("path", "rollout"):
        raise NogoError(f"a vehicle needs a name and a kind of plan, path or rollout; got {vehicle!r}")
    VEHICLES[vehicle.name] = vehicle
    return vehicle


def vehicle(name: str) -> Vehicle:
    """The registered vehicle ``name``."""
    if name not in VEHICLES:
        raise NogoError(f"unknown vehicle {name!r}; known: {', '.join(VEHICLES)}")
    return VEHICLES[name]


def path_vehicles() -> tuple[str, ...]:
    """The names of the vehicles that path planners (exact, PS) plan for."""
    return tuple(n for n, v in VEHICLES.items() if v.kind == "path")
