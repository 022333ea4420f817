"""Every planner as a closed-loop decider: a rollout planner (an agent, pursuit) gives this step's heading
change from a snapshot; a path planner (exact, PS, an agent + PS) gives a path that the vehicle then follows
(:mod:`nogo.simulation.follow`) until its next plan. PS replans from its last solution shifted in time (a
receding horizon), else from the rest of its last path, else from its own guesses."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from nogo.errors import NogoError
from nogo.planners.base import canonical, make_planner, method
from nogo.planners.ps.config import ps_options
from nogo.result import judge_paths, path_plan
from nogo.rl.agent import check_scenario
from nogo.rl.observation import observe
from nogo.scenario import Scenario
from nogo.shortest.routes import Route, sample_route
from nogo.simulation.follow import remainder
from nogo.simulation.snapshot import goal_covered

PS_BUDGET = 0.3
"""Share of the control period a PS decision may spend against the clock (each solve capped at it too, so a
decision ends within about twice it); the first decision, before the start, has none."""
STEP_METHODS_REFUSED = ("step-optimum",)
"""Rollout planners that cannot decide within any control period (a proof search per step)."""


class Decider:
    """One planner in closed loop: ``rollout`` (its decision is a heading change) or a path planner (a path)."""

    def __init__(self, name: str, options: dict[str, Any] | None, scenario: Scenario, clocked: bool = False):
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
        self.ps = None  # PS and an agent + PS replan as a receding horizon, by this PS planner
        if name.endswith("ps"):
            self.ps = self.planner if name == "ps" else make_planner("ps", **ps_options(self.planner.config))
        self.budget = None  # PS's budget after the first decision (``clocked``: the loop charges the period)
        if self.ps is not None and clocked and self.ps.config.budget is None:
            self.budget = PS_BUDGET * scenario.dt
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
        if self.ps is not None:
            plan = self._receding(snap, position, t)
        else:
            plan = self.planner.plan(snap)
        if plan is None or not plan.success or len(plan.points) < 2:
            return None
        self.last = np.asarray(plan.points, dtype=float)
        return self.last

    def _receding(self, snap: Scenario, position: np.ndarray, t: float):
        """PS's receding-horizon plan: from its last solution shifted by the time since (unless a zone has
        appeared since), else from the rest of its last path where that is still clear of the zones' motion,
        else afresh (PS from its own guesses, an agent + PS from the agent's rollout). Against the clock, a
        fresh plan over budget leaves its guess to follow, where that is clear, until PS has finished."""
        start, plan, known = time.perf_counter(), None, len(snap.zones)
        if t > 0 and self.budget is not None and self.ps.config.budget is None:  # against the clock from now on
            clocked = make_planner("ps", **{**ps_options(self.ps.config), "budget": self.budget,
                                             "max_seconds": self.budget})
            clocked.last_solution, self.ps = self.ps.last_solution, clocked
        budget = self.ps.config.budget

        def clock_options() -> dict[str, float]:  # the rest of this decision's budget, for the next planner
            if budget is None:
                return {}
            return {"budget": max(budget - (time.perf_counter() - start), MIN_BUDGET), "max_seconds": budget}

        tried = False  # one attempt whatever the time; more while the budget lasts

        def time_left() -> bool:
            return not tried or budget is None or time.perf_counter() - start < budget

        if self.ps.last_solution is not None and known == self.ps_known:  # no zone appeared since
            plan, tried = self.ps.replan(snap, t - self.ps_time), True
        if plan is None and self.last is not None and time_left():
            rest = remainder(self.last, position)
            if judge_paths(snap, [rest], stop_at_goal=False)[0].success:
                tried = True
                warm = make_planner("ps", **{**ps_options(self.ps.config), **clock_options(), "guess_as_is": True,
                                             "init": path_plan("ps", rest, np.zeros(len(rest)))})
                plan = warm.plan(snap)
                self.ps.last_solution = warm.last_solution
        if (plan is None or not plan.success) and time_left():
            options = clock_options()
            if self.name == "ps":
                fresh = make_planner("ps", **{**ps_options(self.ps.config), **options})
            else:
                fresh = self.planner.with_ps(**options)
            plan = fresh.plan(snap)
            self.ps.last_solution = fresh.last_solution or self.ps.last_solution
            if not plan.success and budget is not None:  # over budget: its guess meanwhile, where clear
                plan = _clear_guess(snap, fresh.last_guesses) or plan
        if self.ps.last_solution is not None:  # a solution from here and now, finished or not
            self.ps_time, self.ps_known = t, known
        return plan


MIN_BUDGET = 1e-6
"""The budget a planner is given when the decision's is spent (it solves its first guess, then stops)."""


def _clear_guess(snap: Scenario, guesses: list):
    """The first of PS's guesses that the judge passes clear of the zones' motion to the goal, as a plan."""
    for g in guesses:
        points = sample_route(g, snap.speed, GUESS_SPACING)[0] if isinstance(g, Route) else np.asarray(g, float)
        if len(points) >= 2 and judge_paths(snap, [points], stop_at_goal=True)[0].success:
            return path_plan("ps", points, np.zeros(len(points)), status="guess")
    return None


GUESS_SPACING = 0.05
"""Seconds between the points of a route followed as a guess."""


def _check_agent(planner, scenario: Scenario, force: bool) -> None:
    """An agent is checked once against the scenario it flies (unless ``force``), and not against each
    snapshot, whose zones have moved on from the scenario's."""
    if not force:
        check_scenario(planner.agent.info, scenario)
    planner.config = replace(planner.config, force=True)
