"""Every planner as a closed-loop decider: a rollout planner (an agent, pursuit) gives this step's heading
change from a snapshot; a path planner (exact, PS, an agent + PS) gives a path that the vehicle then follows
(:mod:`nogo.simulation.follow`) until its next plan. PS replans from its last solution shifted in time (a
receding horizon), else from the rest of its last path, else from its own guesses."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from nogo.errors import NogoError
from nogo.planners.base import canonical, make_planner, method
from nogo.result import judge_paths, path_plan
from nogo.rl.agent import check_scenario
from nogo.rl.observation import observe
from nogo.scenario import Scenario
from nogo.simulation.follow import remainder
from nogo.simulation.snapshot import goal_covered

STEP_METHODS_REFUSED = ("step-optimum",)
"""Rollout planners that cannot decide within any control period (a proof search per step)."""


class Decider:
    """One planner in closed loop: ``rollout`` (its decision is a heading change) or a path planner (a path)."""

    def __init__(self, name: str, options: dict[str, Any] | None, scenario: Scenario):
        name = canonical(name)
        if name in STEP_METHODS_REFUSED:
            raise NogoError(f"method: {name} searches for a proof at each decision and cannot run in closed loop; "
                            "use pursuit, an agent, exact, ps or an agent + ps")
        self.entry = method(name)
        self.rollout = self.entry.stops_at_goal
        self.options = dict(options or {})
        if self.rollout:
            self.options["steps"] = 1  # this step's decision only
        self.name = name
        self.planner = make_planner(name, **self.options)
        self.label = self.planner.method
        self.ps = self.planner if name == "ps" else None
        self.ps_time, self.ps_known = 0.0, -1  # when PS's last plan began, and with how many zones known
        self.last: np.ndarray | None = None  # a path planner's last path, for PS's warm start
        agents = [p for p in (self.planner, getattr(self.planner, "agent", None))
                  if hasattr(p, "policy") and hasattr(p, "config")]
        for agent in agents:  # an agent's planner, or the one inside an agent + PS
            _check_agent(agent, scenario, bool(self.options.get("force")))

    @property
    def predictive(self) -> bool:
        """Whether it is given the zones' velocities: PS and an agent + PS plan against the zones' motion;
        the exact planner, pursuit and the agents see them frozen where they are."""
        return self.name.endswith("ps")

    def decide(self, snap: Scenario, position: np.ndarray, heading: float, t: float):
        """This decision at time ``t``: a heading change (a rollout planner), a path (a path planner), or None
        where the planner found nothing."""
        if not self.predictive and goal_covered(snap):
            return 0.0 if self.rollout else None  # straight on, or on with its last path
        if self.rollout and hasattr(self.planner, "policy"):  # an agent: one forward pass of its policy
            policy = self.planner.policy
            return float(policy(observe(snap, position[None], np.array([heading]), policy.observation))[0])
        if self.rollout:
            plan = self.planner.plan_many(snap, position[None], np.array([heading]))[0]
            actions = plan.details.get("actions")
            return float(actions[0]) if actions is not None and len(actions) else 0.0
        if self.name == "ps":
            plan = self._ps(snap, position, t)
        else:
            plan = self.planner.plan(snap)
        if not plan.success or len(plan.points) < 2:
            return None
        self.last = np.asarray(plan.points, dtype=float)
        return self.last

    def _ps(self, snap: Scenario, position: np.ndarray, t: float):
        """PS's receding-horizon plan: from its last solution shifted by the time since (unless a zone has
        appeared since), else from the rest of its last path where that is still clear of the zones' motion,
        else from its own guesses."""
        plan, known = None, len(snap.zones)
        if self.ps.last_solution is not None and known == self.ps_known:  # no zone appeared since
            plan = self.ps.replan(snap, t - self.ps_time)
        if plan is None and self.last is not None:
            rest = remainder(self.last, position)
            if judge_paths(snap, [rest], stop_at_goal=False)[0].success:
                warm = make_planner("ps", **self.options, init=path_plan("ps", rest, np.zeros(len(rest))),
                                    guess_as_is=True)
                plan = warm.plan(snap)
                self.ps.last_solution = warm.last_solution
        if plan is None or not plan.success:
            plan = self.ps.plan(snap)
        if plan.success:
            self.ps_time, self.ps_known = t, known
        return plan


def _check_agent(planner, scenario: Scenario, force: bool) -> None:
    """An agent is checked once against the scenario it flies (unless ``force``), and not against each
    snapshot, whose zones have moved on from the scenario's."""
    if not force:
        check_scenario(planner.agent.info, scenario)
    planner.config = replace(planner.config, force=True)
