"""The turn-limited vehicle: a Dubins car with the step vehicle's turning circle, starting along the start heading;
its optimum is the turn-limited route (:mod:`nogo.shortest.dubins`), proven where it keeps to the plane's."""

from __future__ import annotations

from nogo.scenario import Scenario
from nogo.shortest.dubins import check_turn_radius, turn_limited_route
from nogo.shortest.routes import Route
from nogo.vehicles.base import Vehicle
from nogo.vehicles.step import initial_heading


class TurnLimitedVehicle(Vehicle):
    """Curvature at most 1 / ``turn_radius``, the start heading given (at the goal by default)."""

    name = "turn-limited"
    summary = "constant speed, the start heading given, turns no tighter than the scenario's turn radius"
    pins_heading = True
    limits_turns = True

    def turn_radius(self, scenario: Scenario) -> float:
        return scenario.turning_radius

    def check(self, scenario: Scenario) -> None:
        check_turn_radius(scenario)

    def route(self, scenario: Scenario, heading: float | None, to: str) -> tuple[Route | None, bool]:
        s = self.on(scenario)
        return turn_limited_route(s, initial_heading(s, s.start) if heading is None else heading, to)
