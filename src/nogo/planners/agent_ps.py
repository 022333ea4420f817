"""A trained agent's rollout as the pseudo-spectral planner's initial guess (``method="ddpg+ps"``, and
``td3+ps``, ``sac+ps``): the combination the paper proposes as future work ("use the feasible paths as the
initial paths and optimize the paths using a numerical optimization method").

The derivation: the docs site, `planners/agent-ps.md`."""

from __future__ import annotations

import copy
import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from nogo.errors import NogoError
from nogo.planners.agent import AgentConfig, AgentPlanner
from nogo.planners.base import ConfiguredPlanner, plan_start
from nogo.planners.ps.config import PSConfig, ps_options
from nogo.result import Plan, judge_plans
from nogo.scenario import Scenario, with_start_unchecked
from nogo.vehicles.step import initial_headings


@dataclass(frozen=True)
class AgentPSConfig(PSConfig, AgentConfig):
    """Options of an agent's rollout refined by PS: the agent's (``agent``, ``steps``, ``force``,
    ``critic_search``) and the PS planner's; ``init`` is the rollout and cannot be set."""

    def __post_init__(self) -> None:
        PSConfig.__post_init__(self)
        AgentConfig.__post_init__(self)

    def _check_init(self) -> None:
        if self.init != "exact":
            raise NogoError("init: the initial guess of an agent + PS plan is the agent's rollout")


class AgentPSPlanner(ConfiguredPlanner, config=AgentPSConfig, method="ddpg+ps"):
    """The agent's rollouts (one batch), then one PS solve per start from each."""

    def __init__(self, config=None, method: str | None = None, **options):
        super().__init__(config, None, **options)
        cfg = self.config
        fields = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(AgentConfig)}
        self.agent = AgentPlanner(AgentConfig(**fields))
        self.method = f"{self.agent.method}+ps"
        if method is not None and method != self.method:
            raise NogoError(f"the agent was trained with {self.agent.method}: use --method {self.method}")

    last_solution = None
    """The PS solution of the last start planned (None where it failed): a receding horizon replans from it."""
    last_guesses: tuple = ()
    """The last start's guesses (the rollout, shortened)."""

    def plan(self, scenario: Scenario) -> Plan:
        return plan_start(self, scenario)

    def with_ps(self, **options) -> AgentPSPlanner:
        """This planner with other PS options, the same agent (not loaded again)."""
        twin = copy.copy(self)
        twin.config = dataclasses.replace(self.config, **options)
        return twin

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        from nogo.planners.ps.planner import PSPlanner  # imports CasADi: not when the CLI reads the config

        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        heads = initial_headings(scenario, starts) if headings is None else np.asarray(headings, dtype=float)
        t0 = time.perf_counter()
        rollouts = self.agent.plan_many(scenario, starts, heads)
        per = (time.perf_counter() - t0) / max(len(starts), 1)
        rollouts = judge_plans(scenario, [dataclasses.replace(r, compute_seconds=per) for r in rollouts],
                               stop_at_goal=True)
        options = ps_options(self.config)
        out = []
        for start, heading, guess in zip(starts, heads, rollouts, strict=False):
            # the free vehicle leaves the heading free unless the scenario fixes one; the turn-limited one
            # starts with the agent's heading
            fixed = heading if self.config.drives.pins_heading or scenario.start_heading is not None else None
            s = with_start_unchecked(scenario, start, fixed)
            ps = PSPlanner(PSConfig(init=guess, **options), method=self.method)
            result = ps.plan(s)
            self.last_solution, self.last_guesses = ps.last_solution, ps.last_guesses
            details = dict(result.details, agent_success=guess.success, agent_reason=guess.reason,
                           agent_steps=guess.details.get("steps"), agent_travel_time=guess.travel_time,
                           agent_compute_seconds=guess.compute_seconds, agent_points=guess.points)
            out.append(dataclasses.replace(result, method=self.method, details=details,
                                           compute_seconds=result.compute_seconds + guess.compute_seconds))
        return out
