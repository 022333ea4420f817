"""The pursuit controller as a planner (``method="pursuit"``): the step vehicle's reference controller
(:mod:`nogo.vehicles.pursuit`), a rollout judged as one."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nogo.planners.base import ConfiguredPlanner
from nogo.result import Plan
from nogo.scenario import Scenario, check_steps
from nogo.vehicles.pursuit import pursuit_plans


@dataclass(frozen=True)
class PursuitConfig:
    """Options of the pursuit controller."""

    steps: int | None = None
    """Rollout length, steps; None: the scenario's ``max_steps``."""

    def __post_init__(self) -> None:
        check_steps(self.steps)


class PursuitPlanner(ConfiguredPlanner, config=PursuitConfig, method="pursuit"):
    """The reference controller as a planner; a rollout, judged as one (first event decides)."""

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        return pursuit_plans(scenario, starts, headings, self.config.steps or scenario.max_steps, self.method)
