"""The step vehicle's optimum from each start: its class, its fewest steps and their proven lower bound, each with
a certificate (a judged path, or a proof)."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from nogo.result import Plan, at_goal, trivial_plan
from nogo.scenario import Scenario, with_start_unchecked
from nogo.vehicles.pursuit import pursuit_plans
from nogo.vehicles.step import initial_headings
from nogo.vehicles.step_optimum.bounds import heading_steps_bound, steps_lower_bound
from nogo.vehicles.step_optimum.config import AT_GOAL_DETAILS, StepOptimumConfig
from nogo.vehicles.step_optimum.reachable import prove_infeasible, search_shorter
from nogo.vehicles.step_optimum.turns import optimise_turns
from nogo.vehicles.step_optimum.wrap_bound import wrap_refutes


class StepOptimum:
    """Feasibility class, fewest steps and its proven lower bound, with the certificate path, from each start."""

    def __init__(self, config: StepOptimumConfig | None = None, method: str = "step-optimum"):
        self.config, self.method = config or StepOptimumConfig(), method

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        headings = initial_headings(scenario, starts) if headings is None else np.asarray(headings, dtype=float)
        n_steps = self.config.steps or scenario.max_steps
        paths = pursuit_plans(scenario, starts, headings, n_steps)
        lower = steps_lower_bound(scenario, starts)
        plans = []
        there = at_goal(scenario, starts)
        for i, (start, heading, path) in enumerate(zip(starts, headings, paths, strict=False)):
            if there[i]:
                plans.append(trivial_plan(self.method, start, **AT_GOAL_DETAILS))
                continue
            t0 = time.perf_counter()
            answer = self._one(with_start_unchecked(scenario, start, heading), path, lower[i], n_steps)
            # the time of this start's pursuit and of its proofs (the path's own is pursuit's alone)
            plans.append(replace(answer, compute_seconds=path.compute_seconds + time.perf_counter() - t0))
        return plans

    def _one(self, s: Scenario, path: Plan, low: float, n_steps: int) -> Plan:
        """The answer for one start (``s.start`` headed ``s.start_heading``) from pursuit's ``path`` and the
        length bound ``low``."""
        closed = path.success and (path.details["steps"] <= low or self.config.classes_only)
        if math.isfinite(low) and not closed:
            low = max(low, heading_steps_bound(s, s.start, s.start_heading))  # needed: count the turn too
        if not path.success and low > n_steps:  # the bound alone: more steps than allowed, or none
            proof = "unreachable" if math.isinf(low) else "steps"
            return _no_path(self.method, path, "infeasible", _whole(low), proof)
        if path.success:
            path, lower = self._fewest(s, path, int(low))
            return _certificate(self.method, path, "feasible", lower)
        verdict, found = prove_infeasible(s, self.config, n_steps)
        proof = "reachable_set" if verdict == "infeasible" else None
        if verdict == "unknown":  # no proof for any number of steps: perhaps one within the steps allowed
            found, proven, _ = search_shorter(s, self.config, n_steps, int(low))
            low = max(low, proven)  # what the search proved stands, whatever the class
            if proven > n_steps:
                verdict, proof = "infeasible", "steps"
        if found is not None:
            found, lower = self._fewest(s, found, int(low))
            return _certificate(self.method, found, "feasible", lower)
        return _no_path(self.method, path, verdict, _whole(low), proof)

    def _fewest(self, scenario: Scenario, path: Plan, lower: int) -> tuple[Plan, int]:
        """Lower the step count of ``path`` or prove it optimal, within the budget: first by optimising the
        turns for one step fewer (a local search that can only find paths, each judged), then by the search
        over boxes of turn sequences, which can also prove that none exists. The optimisation runs for every
        step fewer, not only where it is the bound itself: pursuit's path can be far above the optimum (a
        heading away from the goal, a small turn limit), and one step at a time from the last path found it
        takes 63 steps off 67 random scenarios whose count was undecided (19 to 21 of them proven), for 8 %
        more time. With ``classes_only``, the path as it is."""
        steps, budget = path.details["steps"], self.config.max_work
        while steps > lower and budget > 0 and not self.config.classes_only:
            better = optimise_turns(scenario, path.details["actions"], steps - 1, self.config.tries)
            if better is not None:
                path, steps = better, better.details["steps"]
                continue
            better, proven, used = search_shorter(scenario, self.config, steps - 1, lower, budget)
            budget -= used
            if better is None:
                if proven < steps and self.config.wrap_work and \
                        wrap_refutes(scenario, scenario.start, steps - 1, self.config.wrap_work,
                                     self.config.wrap_windows)[0]:
                    return path, steps  # the wrap bound: no path of steps - 1 (module wrap)
                return path, max(lower, proven)
            path, steps = better, better.details["steps"]
        return path, lower


def _certificate(method: str, path: Plan, cls: str, lower: int) -> Plan:
    steps = int(path.details["steps"])
    details = dict(path.details, **{"class": cls, "steps": steps, "steps_lower_bound": lower,
                                    "optimal": steps == lower})
    return replace(path, method=method, details=details)


def _whole(lower: float) -> int | None:
    """A step bound as a whole number; None where it is infinite (no path at all)."""
    return None if math.isinf(lower) else int(lower)


def _no_path(method: str, path: Plan, cls: str, lower: int | None, proof: str | None) -> Plan:
    """No path: ``cls`` infeasible with its ``proof`` (``"unreachable"``, ``"steps"`` or ``"reachable_set"``),
    or unknown (``proof`` None)."""
    start = np.asarray(path.points[:1], dtype=float)
    reason = "infeasible" if cls == "infeasible" else "unknown"
    return Plan(method, start, np.zeros(1), False, reason, math.nan, math.nan, 0.0,
                {"class": cls, "steps": None, "steps_lower_bound": lower, "proof": proof,
                 "pursuit_reason": path.reason})
