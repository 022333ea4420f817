"""The free vehicle: constant speed, any start heading, instant turns; its optimum is the exact shortest route
(:mod:`nogo.shortest.oracle`)."""

from __future__ import annotations

import numpy as np

from nogo.scenario import Scenario
from nogo.shortest.oracle import exact_lengths, exact_lengths_to_neighbourhood, free_route, neighbourhood_exact
from nogo.shortest.routes import Route
from nogo.vehicles.base import Reference, Vehicle


class FreeVehicle(Vehicle):
    """The paper's optimisers' vehicle: the PS transcription's state [P, V] with |V| fixed, no turn limit."""

    name = "free"
    summary = "constant speed, any start heading, instant turns"

    def route(self, scenario: Scenario, heading: float | None, to: str) -> tuple[Route | None, bool]:
        return free_route(self.on(scenario), to)

    def references(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None, to: str,
                   **options) -> list[Reference]:
        """Vectorised over the starts: the exact lengths to the goal, or to its neighbourhood."""
        s = self.on(scenario)
        lengths = exact_lengths(s, starts) if to == "goal" else exact_lengths_to_neighbourhood(s, starts)
        proven = to == "goal" or neighbourhood_exact(s)
        return [Reference(self.name, to, float(length) / s.speed, float(length), proven) for length in lengths]
