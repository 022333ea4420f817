"""The step vehicle's optimum as a planner (``method="step-optimum"``; the old name ``vehicle`` is an alias):
each start's class, fewest steps and proven lower bound (:mod:`nogo.vehicles.step_optimum`)."""

from __future__ import annotations

import numpy as np

from nogo.planners.base import ConfiguredPlanner
from nogo.result import Plan
from nogo.scenario import Scenario
from nogo.vehicles.step_optimum import AT_GOAL_DETAILS, StepOptimum, StepOptimumConfig


class StepOptimumPlanner(ConfiguredPlanner, config=StepOptimumConfig, method="step-optimum"):
    """Feasibility class, fewest steps and its proven lower bound, with the certificate path."""

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        return StepOptimum(self.config, self.method).plan_many(scenario, starts, headings)

    def trivial_details(self) -> dict:
        """A start at the goal: feasible in 0 steps, proven."""
        return AT_GOAL_DETAILS
