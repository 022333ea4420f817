"""Planning with a trained agent (``method="ddpg"``, ``"td3"``, ``"sac"``): its deterministic policy rolled out
on the step vehicle, judged like every other plan (a rollout stops at its first event). The agent file decides
the algorithm; a method that disagrees with it is refused."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from nogo.errors import NogoError
from nogo.planners.base import plan_start
from nogo.result import Plan
from nogo.rl.agent import Agent, check_scenario, load_agent
from nogo.rl.rollout import rollout, to_plans
from nogo.scenario import Scenario, check_steps


@dataclass(frozen=True)
class AgentConfig:
    """Options of planning with a trained agent."""

    agent: str | None = None
    """The agent file (``nogo train``), or an :class:`~nogo.rl.agent.Agent` in Python."""
    steps: int | None = None
    """Rollout length, steps; None: the scenario's ``max_steps``."""
    force: bool = False
    """Use an agent trained on a scenario that differs in goal, zones, speed, dt, bounds or turn limit."""

    def __post_init__(self) -> None:
        check_steps(self.steps)


class RLPlanner:
    """Rollouts of a saved agent; ``plan(scenario)`` from its start, ``plan_many`` from many starts at once."""

    stops_at_goal = True

    def __init__(self, config: AgentConfig | None = None, method: str | None = None, **options):
        self.config = replace(config or AgentConfig(), **options)
        agent = self.config.agent
        if agent is None:
            raise NogoError("planning with an agent needs one: --agent FILE.zip")
        self.agent = agent if isinstance(agent, Agent) else load_agent(Path(agent))
        self.method = self.agent.info.algo
        if method is not None and method != self.method:
            raise NogoError(f"the agent {str(self.agent.path or '')!r} was trained with {self.method}, not "
                            f"{method}: use --method {self.method}")
        self.policy = self.agent.policy

    def plan(self, scenario: Scenario) -> Plan:
        return plan_start(self, scenario)

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        """One batched rollout from every start (one policy forward per step for all of them)."""
        if not self.config.force:
            check_scenario(self.agent.info, scenario)
        r = rollout(self.policy, scenario, starts, headings, n_steps=self.config.steps or scenario.max_steps)
        return to_plans(r, scenario, self.method, agent=str(self.agent.path) if self.agent.path else None)
