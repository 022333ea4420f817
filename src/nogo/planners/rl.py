"""Planning with a trained agent (``method="ddpg"``, ``"td3"``, ``"sac"``): its deterministic policy rolled out
in the environment's dynamics, judged like every other plan (a rollout stops at its first event)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nogo.plan import Plan
from nogo.scenario import Scenario


class RLPlanner:
    """Rollouts of a saved agent; ``plan(scenario)`` from its start, ``plan_many`` from many starts at once."""

    stops_at_goal = True

    def __init__(self, agent=None, steps: int | None = None, force: bool = False):
        from nogo.rl.agent import Agent, load_agent
        if agent is None:
            from nogo.errors import NogoError
            raise NogoError("planning with an agent needs one: --agent FILE")
        self.agent = agent if isinstance(agent, Agent) else load_agent(Path(agent))
        self.policy = self.agent.policy
        self.steps = steps
        self.force = force
        self.method = self.agent.info.config["algo"]

    def plan(self, scenario: Scenario) -> Plan:
        return self.plan_many(scenario, np.array([scenario.start]))[0]

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        """One batched rollout from every start (one policy forward per step for all of them)."""
        from nogo.rl.agent import check_scenario
        from nogo.rl.rollout import rollout, to_plans
        if not self.force:
            check_scenario(self.agent.info, scenario)
        r = rollout(self.policy, scenario, starts, headings, n_steps=self.steps or scenario.max_steps)
        return to_plans(r, scenario, self.method, agent=str(self.agent.path) if self.agent.path else None)
