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
from nogo.rl.policy import check_critic_search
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
    trust: bool = False
    """Load an agent file of the older pickled layout: unpickling runs any code it holds, so only for a file
    whose source you trust (once loaded, ``nogo convert-agent`` saves it in the layout that holds no code)."""
    critic_search: int = 0
    """At each step, the turn the agent's critic values most among the actor's own and this many evenly
    spread over the range (both limits among them); 0: the actor alone, as the paper plans. The critic
    often knows which way round a zone, or back from a bound, pays where the actor's smooth output is still
    on the wrong side. It costs ten critic evaluations a step and can cost a step
    where the actor was already at the optimum (the specialised agent: 22 steps with it, 21 without)."""

    def __post_init__(self) -> None:
        check_steps(self.steps)
        check_critic_search(self.critic_search)


class AgentPlanner:
    """Rollouts of a saved agent; ``plan(scenario)`` from its start, ``plan_many`` from many starts at once."""

    stops_at_goal = True

    def __init__(self, config: AgentConfig | None = None, method: str | None = None, **options):
        self.config = replace(config or AgentConfig(), **options)
        agent = self.config.agent
        if agent is None:
            raise NogoError("planning with an agent needs one: --agent FILE.zip")
        self.agent = agent if isinstance(agent, Agent) else load_agent(Path(agent), trust=self.config.trust)
        self.method = self.agent.info.algo
        if method is not None and method != self.method:
            raise NogoError(f"the agent {str(self.agent.path or '')!r} was trained with {self.method}, not "
                            f"{method}: use --method {self.method}")
        self.policy = self.agent.searching(self.config.critic_search)

    def plan(self, scenario: Scenario) -> Plan:
        return plan_start(self, scenario)

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        """One batched rollout from every start (one policy forward per step for all of them)."""
        if not self.config.force:
            check_scenario(self.agent.info, scenario)
        r = rollout(self.policy, scenario, starts, headings, n_steps=self.config.steps or scenario.max_steps)
        return to_plans(r, scenario, self.method, agent=str(self.agent.path) if self.agent.path else None,
                        critic_search=self.config.critic_search)
