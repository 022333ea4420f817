"""An agent on layouts it never saw (``nogo evaluate``): random layouts of the held-out stream
(:data:`nogo.layouts.HELD_OUT`) and, if asked, the built-in scenarios, each with its start grid; on each, the
share of the step vehicle's feasible starts (its reference's classes, :func:`nogo.reference.own_reference`)
the agent reaches, its steps against the fewest, and the same for pursuit."""

from __future__ import annotations

import functools
import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from nogo.errors import NogoError
from nogo.layouts import HELD_OUT, MAX_LAYOUTS, random_layouts
from nogo.maps.executor import Executor, SerialExecutor
from nogo.maps.runner import grid_starts
from nogo.planners.agent import AgentPlanner
from nogo.planners.base import check_zones, plan_many
from nogo.reference import own_reference
from nogo.rl.agent import Agent, AgentInfo, load_agent, read_info
from nogo.rl.policy import check_critic_search
from nogo.scenario import Scenario, builtin_names, builtin_scenario
from nogo.validation import check_number, check_whole

MAX_SPACING = 1000.0
"""Widest grid spacing (one start per layout, the grid's centre)."""
WORST_SHARE = 0.1
"""The worst decile: the layouts whose share reached is in the lowest tenth."""


@dataclass(frozen=True)
class PlannerScore:
    """How one planner fared on one layout's feasible starts."""

    reached: int
    """Feasible starts from which it reached the goal's neighbourhood."""
    steps_over: tuple[int, ...]
    """Its steps less the fewest found, at each feasible start it reached."""
    beyond: int
    """Starts it reached that the reference does not call feasible (none, if the reference is right)."""


@dataclass(frozen=True)
class LayoutScore:
    """One layout: its feasible starts and each planner's score on them."""

    name: str
    zones: int
    starts: int
    """Grid starts outside the zones."""
    feasible: int
    """Of them, the step vehicle's feasible ones (the reference's class)."""
    agent: PlannerScore
    pursuit: PlannerScore
    scenario: Scenario = field(repr=False, compare=False)
    points: np.ndarray = field(repr=False, compare=False)
    """The grid starts (n, 2)."""
    classes: tuple[str, ...] = field(repr=False, compare=False)
    agent_success: np.ndarray = field(repr=False, compare=False)

    def share(self, planner: str = "agent") -> float:
        """The share of the feasible starts ``planner`` (``agent`` or ``pursuit``) reached (1 where none)."""
        score = self.agent if planner == "agent" else self.pursuit
        return score.reached / self.feasible if self.feasible else 1.0


@dataclass(frozen=True)
class HeldOutResult:
    """Every layout's score, and the totals."""

    agent: str
    seed: int
    spacing: float
    layouts: tuple[LayoutScore, ...]

    def share(self, planner: str = "agent") -> float:
        """Feasible starts reached over all the layouts."""
        feasible = sum(s.feasible for s in self.layouts)
        score = [s.agent if planner == "agent" else s.pursuit for s in self.layouts]
        return sum(c.reached for c in score) / feasible if feasible else 1.0

    def worst_decile(self, planner: str = "agent") -> float:
        """The share reached over the worst tenth of the random layouts (at least one)."""
        drawn = sorted((s for s in self.layouts if s.name.startswith("layout-")), key=lambda s: s.share(planner))
        worst = drawn[:max(1, math.ceil(WORST_SHARE * len(drawn)))]
        feasible = sum(s.feasible for s in worst)
        reached = sum((s.agent if planner == "agent" else s.pursuit).reached for s in worst)
        return reached / feasible if feasible else 1.0

    def median_steps_over(self, planner: str = "agent") -> float:
        scores = [s.agent if planner == "agent" else s.pursuit for s in self.layouts]
        return median_or_nan([v for score in scores for v in score.steps_over])

    def to_dict(self) -> dict:
        def planner(p: str) -> dict:
            return {"share": self.share(p), "worst_decile": self.worst_decile(p),
                    "median_steps_over_fewest": self.median_steps_over(p)}
        return {"agent_file": self.agent, "seed": self.seed, "spacing": self.spacing,
                "agent": planner("agent"), "pursuit": planner("pursuit"),
                "layouts": [{"name": s.name, "zones": s.zones, "starts": s.starts, "feasible": s.feasible,
                             "agent_share": s.share("agent"), "pursuit_share": s.share("pursuit"),
                             "agent_beyond": s.agent.beyond, "pursuit_beyond": s.pursuit.beyond,
                             "agent_median_steps_over": median_or_nan(s.agent.steps_over),
                             "pursuit_median_steps_over": median_or_nan(s.pursuit.steps_over)} for s in self.layouts]}


def median_or_nan(values) -> float:
    """The median of ``values``; nan for none."""
    return float(statistics.median(values)) if values else math.nan


def held_out_scenarios(info: AgentInfo, layouts: int, seed: int, builtins: bool = False) -> list[Scenario]:
    """The layouts of ``seed`` in the held-out stream, with the agent's bounds and dynamics, then (with
    ``builtins``) every built-in scenario."""
    out = random_layouts(layouts, seed, HELD_OUT, like=info.scenario_)
    return out + ([builtin_scenario(n) for n in builtin_names()] if builtins else [])


def score_layout(planner: AgentPlanner, s: Scenario, spacing: float, extent: float = 500.0) -> LayoutScore:
    """One layout's :class:`LayoutScore` over its start grid (headings by its rule, at the goal)."""
    check_zones(s, planner.method)
    _, starts, _ = grid_starts(s, extent, spacing)
    refs = own_reference(s, planner.method, starts=starts)
    classes = tuple(r.cls or "unknown" for r in refs)
    feasible = np.array([c == "feasible" for c in classes])
    fewest = np.array([r.steps if r.steps is not None else -1 for r in refs])
    scores, success = [], None
    for plans in (plan_many(s, starts, planner=planner), plan_many(s, starts, "pursuit")):
        ok = np.array([p.success for p in plans], dtype=bool)
        steps = np.array([p.details.get("steps", -1) if p.success else -1 for p in plans])
        both = ok & feasible & (fewest >= 0)
        scores.append(PlannerScore(int((ok & feasible).sum()), tuple(int(v) for v in steps[both] - fewest[both]),
                                   int((ok & ~feasible).sum())))
        success = ok if success is None else success
    return LayoutScore(s.name, len(s.zones), len(starts), int(feasible.sum()), scores[0], scores[1], s, starts,
                       classes, success)


def evaluate_agent(agent: str | Agent, layouts: int, seed: int, spacing: float = 50.0, builtins: bool = False,
                   trust: bool = False, executor: Executor | None = None,
                   progress: Callable[[int, int], None] | None = None, critic_search: int = 0) -> HeldOutResult:
    """Score ``agent`` (a file, or an :class:`~nogo.rl.agent.Agent`) on ``layouts`` held-out layouts of
    ``seed`` (and the built-ins with ``builtins``), each over its grid of ``spacing``; one layout a task of
    ``executor`` (:mod:`nogo.maps.executor`; an agent file only), in this process without one; the agent plans with
    ``critic_search`` (:attr:`nogo.planners.agent.AgentConfig.critic_search`)."""
    info = check_evaluation(agent, layouts, seed, spacing, critic_search)
    scenarios = held_out_scenarios(info, layouts, seed, builtins)
    if not scenarios:
        raise NogoError("nothing to evaluate: no layouts (--layouts 0) and no built-ins (--builtins)")
    path = str(agent) if not isinstance(agent, Agent) else None
    if executor is None or path is None:
        loaded = agent if isinstance(agent, Agent) else load_agent(agent, trust=trust)
        job = _ScoreJob("", spacing, trust, critic_search, AgentPlanner(agent=loaded, critic_search=critic_search))
        executor = SerialExecutor()
    else:
        job = _ScoreJob(path, spacing, trust, critic_search)
    scores: list[LayoutScore | None] = [None] * len(scenarios)
    for done, (i, score) in enumerate(executor.run(job, scenarios)):
        scores[i] = score
        if progress is not None:
            progress(done + 1, len(scenarios))
    return HeldOutResult(path or "", seed, spacing, tuple(s for s in scores if s is not None))


def check_evaluation(agent: str | Agent, layouts: int, seed: int, spacing: float, critic_search: int = 0) -> AgentInfo:
    """The agent's record, once it is known to be an any-layout agent and the other settings valid (nothing
    heavy is loaded: torch stays out of this process until workers have forked)."""
    info = agent.info if isinstance(agent, Agent) else read_info(agent)
    kind = info.config.get("agent")
    if kind != "any-layout":
        raise NogoError(f"evaluating on unseen layouts takes an any-layout agent (nogo train --agent any-layout); "
                        f"this one is {kind} and plans only on its own scenario")
    check_whole("layouts", layouts, low=0, high=MAX_LAYOUTS)
    check_whole("seed", seed, low=0)
    check_number("spacing", spacing, 0.0, MAX_SPACING)
    check_critic_search(critic_search)
    return info


@functools.lru_cache(maxsize=2)
def _planner(path: str, trust: bool, critic_search: int) -> AgentPlanner:
    return AgentPlanner(agent=path, trust=trust, critic_search=critic_search)


@dataclass
class _ScoreJob:
    """One layout's score, in whichever process runs it (the agent loaded once a process)."""

    path: str
    spacing: float
    trust: bool
    critic_search: int = 0
    planner: AgentPlanner | None = None

    def __call__(self, s: Scenario) -> LayoutScore:
        planner = self.planner or _planner(self.path, self.trust, self.critic_search)
        return score_layout(planner, s, self.spacing)

    def __getstate__(self) -> dict:
        return {**self.__dict__, "planner": None}
