"""The paper's step vehicle as the registry knows it: it drives rollouts (:mod:`nogo.vehicles.step`), and its
optimum is the fewest steps to the goal's neighbourhood (:mod:`nogo.vehicles.step_optimum`)."""

from __future__ import annotations

import math

import numpy as np

from nogo.result import judge_plans
from nogo.scenario import Scenario
from nogo.vehicles.base import Reference, Vehicle
from nogo.vehicles.step_optimum import StepOptimum, StepOptimumConfig


class StepVehicleEntry(Vehicle):
    """Constant speed |V|, heading changed by at most ``max_turn`` each step of ``dt`` (the paper's eqs. 6-7)."""

    name = "step"
    kind = "rollout"
    summary = "the paper's vehicle: a step of speed x dt each dt, turning by at most max_turn between steps"
    pins_heading = True

    def references(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None,
                   to: str = "neighbourhood", **options) -> list[Reference]:
        """The step optimum of each start (``options``: :class:`StepOptimumConfig` fields), judged."""
        plans = judge_plans(scenario, StepOptimum(StepOptimumConfig(**options)).plan_many(scenario, starts, headings),
                            stop_at_goal=True)
        out = []
        for p in plans:
            d = p.details
            steps, lower = d.get("steps"), d.get("steps_lower_bound")
            if steps is not None:
                time, length = steps * scenario.dt, float(p.length)
            else:
                time = length = math.inf if d["class"] == "infeasible" else math.nan
            proven = (steps is not None and steps == lower) or d["class"] == "infeasible"
            out.append(Reference(self.name, "neighbourhood", time, length, proven, steps, lower, d["class"]))
        return out
