"""The planner protocol, the one registry of methods, and the calls that run a planner and judge its result.

Adding a planner is one module and one :func:`register` line below: the CLI's ``--method`` choices and option
flags, maps, the reproduction and the parametrised tests all read :data:`METHODS`.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import time
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from nogo.errors import NogoError
from nogo.result import Plan, at_goal, judge_plans, trivial_plan
from nogo.scenario import Scenario, check_starts, with_start_unchecked
from nogo.vehicles.step_optimum.config import STEP_MAX_ZONES

PLANS = ("path", "rollout")
"""The kinds of plan a method returns: a ``path``, planned whole for a path vehicle (its ``vehicle`` option,
:mod:`nogo.vehicles`; the exact and PS planners, an agent's rollout refined by PS), which must stay clear to
the goal (or its neighbourhood); or a ``rollout`` of the step vehicle, driven a step at a time (agents,
pursuit, the step optimum), which the first event along it decides and which stops at the goal's
neighbourhood."""


@runtime_checkable
class Planner(Protocol):
    """What every planner offers; results are judged by :func:`plan` / :func:`plan_many`, never by the planner."""

    method: str
    """The registry name it was made under."""
    stops_at_goal: bool
    """True for rollouts: the first event along the path decides, and the path ends in the goal's
    neighbourhood; False for complete paths to the goal, which must stay clear to their end."""

    def plan(self, scenario: Scenario) -> Plan:
        """A path from ``scenario.start`` (with its ``start_heading``, where the vehicle has one)."""
        ...

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        """Paths from many starts (N, 2); ``headings`` (N,) radians, None: the scenario's rule."""
        ...


MAX_ZONES = 1000
"""The most zones any method plans among (the tangent graph has four bitangents per pair of zones)."""


PS_MAX_ZONES = 500
"""The most zones PS plans among: a path constraint per zone at every node (500 zones: about 20 s a path and
0.4 GB; 1,000: minutes and gigabytes)."""



@dataclass(frozen=True, kw_only=True)
class Method:
    """One registered planner: where its class and its options live (imported only when used)."""

    name: str
    planner: str
    """``module:Class``; the class takes ``(config=None, **options)`` and ``method=name``."""
    config: str
    """``module:Class`` of its options dataclass (light to import: the CLI builds flags from it)."""
    plans: str
    """The kind of plan it returns, one of :data:`PLANS`."""
    summary: str
    vectorised: bool
    """True: ``plan_many`` runs all starts at once in this process; False: a loop worth spreading over
    processes (maps send chunks of starts to an executor)."""
    requires: str | tuple[str, ...] | None = None
    """Optional dependencies it needs (pip extras), named in the error when absent."""
    max_zones: int = MAX_ZONES
    """The most zones it plans among; a scenario with more is refused at once, naming a method that takes
    more (the limits are measured: benchmarks/exact/bench_zones)."""

    def __post_init__(self) -> None:
        if self.plans not in PLANS:
            raise NogoError(f"method {self.name!r}: plans must be one of {PLANS}, got {self.plans!r}")

    @property
    def stops_at_goal(self) -> bool:
        """Whether its plans are rollouts (they stop at the goal's neighbourhood, the first event decides)."""
        return self.plans == "rollout"

    def drives(self, options: dict[str, Any] | None = None) -> tuple[str, str]:
        """The vehicle its plans with ``options`` drive and where they end: a rollout the step vehicle to the
        neighbourhood; a path the vehicle and end its options name (the free vehicle to the goal)."""
        if self.stops_at_goal:
            return "step", "neighbourhood"
        options = options or {}
        return options.get("vehicle", "free"), options.get("to", "goal")

    def config_class(self) -> type:
        return _load(self.config)

    @property
    def requirements(self) -> tuple[str, ...]:
        return () if self.requires is None else (self.requires,) if isinstance(self.requires, str) else self.requires

    def make(self, **options: Any) -> Planner:
        for need in self.requirements:
            require(need, f"--method {self.name}")
        cls = _load(self.planner)
        known = {f.name for f in dataclasses.fields(self.config_class())}
        unknown = sorted(set(options) - known - {"config"})
        if unknown:
            raise NogoError(f"unknown option {unknown[0]!r} for method {self.name!r}; "
                            f"known: {', '.join(sorted(known))}")
        return cls(method=self.name, **options)


_EXTRA = {"casadi": "ps", "stable_baselines3": "rl"}


def available(module: str) -> bool:
    """Whether an optional dependency can be imported (without importing it)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # ValueError: blocked (sys.modules[name] = None)
        return False


def require(module: str, what: str) -> None:
    """A clear error, naming the pip extra, where ``what`` needs an optional dependency that is absent."""
    if not available(module):
        raise NogoError(f"{what} needs {module}: pip install 'nogo[{_EXTRA[module]}]'")


METHODS: dict[str, Method] = {}
"""Every planner by name, in the order registered."""


def register(method: Method) -> None:
    METHODS[method.name] = method


def _load(target: str):
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


register(Method(name="exact", planner="nogo.planners.exact:ExactPlanner", config="nogo.planners.exact:ExactConfig",
                plans="path", vectorised=True,
                summary="the true shortest path (tangents and arcs; a visibility graph for several zones)"))
register(Method(name="ps", planner="nogo.planners.ps.planner:PSPlanner", config="nogo.planners.ps.config:PSConfig",
                plans="path", vectorised=False, requires="casadi", max_zones=PS_MAX_ZONES,
                summary="multi-interval LGL pseudo-spectral optimal control (CasADi / IPOPT)"))
register(Method(name="pursuit", planner="nogo.planners.pursuit:PursuitPlanner",
                config="nogo.planners.pursuit:PursuitConfig", plans="rollout", vectorised=True,
                summary="reference controller: heads along the exact path's first leg within the turn limit"))
register(Method(name="step-optimum", planner="nogo.planners.step_optimum:StepOptimumPlanner",
                config="nogo.vehicles.step_optimum.config:StepOptimumConfig", plans="rollout", vectorised=False,
                max_zones=STEP_MAX_ZONES,
                summary="the step vehicle's optimum: feasible (a path) / infeasible (a proof) / unknown, fewest "
                        "steps with a proven lower bound"))
for _algo in ("ddpg", "td3", "sac"):
    register(Method(name=_algo, planner="nogo.planners.agent:AgentPlanner", config="nogo.planners.agent:AgentConfig",
                    plans="rollout", vectorised=True, requires="stable_baselines3", max_zones=STEP_MAX_ZONES,
                    summary=f"a trained {_algo.upper()} agent (nogo train --algo {_algo}) rolled out"))
for _algo in ("ddpg", "td3", "sac"):
    register(Method(name=f"{_algo}+ps", planner="nogo.planners.agent_ps:AgentPSPlanner",
                    config="nogo.planners.agent_ps:AgentPSConfig", plans="path", vectorised=False,
                    requires=("stable_baselines3", "casadi"), max_zones=min(PS_MAX_ZONES, STEP_MAX_ZONES),
                    summary=f"a trained {_algo.upper()} agent's rollout as the PS planner's initial guess"))


STEP_OPTIMUM = "step-optimum"
"""The step vehicle's optimum, as the registry names it."""
ALIASES = {"vehicle": STEP_OPTIMUM}
"""Old method names, still accepted: each the registered method it now names."""


def canonical(name: str) -> str:
    """The registered name of method ``name`` (an old name in :data:`ALIASES` gives its new one)."""
    return ALIASES.get(name, name)


def method(name: str) -> Method:
    """The registered method ``name`` (or an old name of one, :data:`ALIASES`)."""
    name = canonical(name)
    if name not in METHODS:
        raise NogoError(f"unknown method {name!r}; known: {', '.join(METHODS)}")
    return METHODS[name]


def make_planner(name: str, **options: Any) -> Planner:
    """The planner for method ``name``, built with ``options`` (fields of its config dataclass)."""
    return method(name).make(**options)


def plan(scenario: Scenario, method: str = "exact", planner: Planner | None = None, **options: Any) -> Plan:
    """Plan a path with ``method`` (or a given ``planner``) and re-check it with the one judge."""
    _check_scenario(scenario, planner.method if planner is not None else method)
    planner = planner if planner is not None else make_planner(method, **options)
    if at_goal(scenario, [scenario.start])[0]:
        return _trivial(planner, scenario.start)
    t0 = time.perf_counter()
    result = planner.plan(scenario)
    if not result.compute_seconds:
        result = dataclasses.replace(result, compute_seconds=time.perf_counter() - t0)
    return judge_plans(scenario, [result], stop_at_goal=planner.stops_at_goal)[0]


def plan_many(scenario: Scenario, starts, method: str = "exact", planner: Planner | None = None,
              headings=None, **options: Any) -> list[Plan]:
    """Plan from every start (N, 2) with ``method`` (or ``planner``) and judge every result. ``headings``
    (N,) radians fix the start headings; None: the scenario's rule. Starts outside the bounds are planned
    and judged like any other (they fail ``out_of_bounds``); a start inside a zone is an error."""
    _check_scenario(scenario, planner.method if planner is not None else method)
    planner = planner if planner is not None else make_planner(method, **options)
    pts = _checked_starts(scenario, starts)
    heads = None if headings is None else _checked_headings(headings, len(pts))
    there = at_goal(scenario, pts)
    todo = np.flatnonzero(~there)
    t0 = time.perf_counter()
    planned = planner.plan_many(scenario, pts[todo], None if heads is None else heads[todo]) if len(todo) else []
    per = (time.perf_counter() - t0) / max(len(todo), 1)
    planned = [p if p.compute_seconds else dataclasses.replace(p, compute_seconds=per) for p in planned]
    plans: list[Plan] = [_trivial(planner, pts[i]) for i in range(len(pts))]
    for i, p in zip(todo, judge_plans(scenario, planned, stop_at_goal=planner.stops_at_goal), strict=True):
        plans[i] = p
    return plans


def _trivial(planner, start) -> Plan:
    """A start at the goal: the trivial plan, with the details the planner gives it (a rollout: 0 steps)."""
    details = getattr(planner, "trivial_details", None)
    extra = details() if details is not None else ({"steps": 0, "actions": np.zeros(0), "time_to_neighbourhood": 0.0}
                                                    if planner.stops_at_goal else {})
    return trivial_plan(planner.method, start, **extra)


def _check_scenario(scenario, name: str) -> None:
    if not isinstance(scenario, Scenario):
        raise NogoError(f"scenario must be a nogo.Scenario (nogo.builtin_scenario, nogo.load_scenario), got "
                        f"{type(scenario).__name__}")
    check_zones(scenario, name)


def check_zones(scenario: Scenario, name: str) -> None:
    """Refuse, at once, a scenario with more zones than method ``name`` plans among, naming one that takes
    more where there is one."""
    m, n = METHODS.get(canonical(name)), len(scenario.zones)
    limit = m.max_zones if m is not None else MAX_ZONES
    if n <= limit:
        return
    more = max((other for other in METHODS.values() if other.max_zones >= n), key=lambda o: o.max_zones,
               default=None)
    hint = f"use --method {more.name} (up to {more.max_zones}) or fewer zones" if more else \
        f"no method plans among more than {max(o.max_zones for o in METHODS.values())}: use fewer zones"
    raise NogoError(f"zones: method {name} plans among at most {limit} zones and the scenario has {n}; {hint}")


class ConfiguredPlanner:
    """What planners share: a frozen config of options, made from a config and/or keyword options, and the
    registry name they were made under, whose entry says what kind of plan they make. A planner declares
    them in its class line: ``class PursuitPlanner(ConfiguredPlanner, config=PursuitConfig, method="pursuit")``."""

    config_class: type
    default_method: str

    def __init_subclass__(cls, config: type | None = None, method: str = "", **kwargs):
        super().__init_subclass__(**kwargs)
        cls.config_class, cls.default_method = config, method

    @property
    def stops_at_goal(self) -> bool:
        """Whether its plans are rollouts, as its registry entry says."""
        return METHODS[canonical(self.method)].stops_at_goal

    def __init__(self, config=None, method: str | None = None, **options):
        self.config = dataclasses.replace(config or self.config_class(), **options)
        self.method = method or self.default_method

    def plan(self, scenario: Scenario) -> Plan:
        """The path from the scenario's start: ``plan_many`` of that one start."""
        return plan_start(self, scenario)


def plan_start(planner, scenario: Scenario) -> Plan:
    """``plan`` of a vectorised planner: its ``plan_many`` from the scenario's start."""
    return planner.plan_many(scenario, np.array([scenario.start], dtype=float))[0]


def plan_each(planner, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None) -> list[Plan]:
    """``plan_many`` as a loop of ``plan`` (for planners that solve one start at a time)."""
    out = []
    for i, start in enumerate(starts):
        heading = scenario.start_heading if headings is None else float(headings[i])
        out.append(planner.plan(with_start_unchecked(scenario, start, heading)))
    return out


def _checked_starts(scenario: Scenario, starts) -> np.ndarray:
    pts = check_starts(starts)
    centers = np.array([z.center for z in scenario.zones])
    radii = np.array([z.radius for z in scenario.zones])
    inside = np.hypot(*(pts[:, None, :] - centers[None]).transpose(2, 0, 1)) <= radii
    if inside.any():
        i, j = np.argwhere(inside)[0]
        raise NogoError(f"start {pts[i].tolist()} lies inside or on zones[{j}]")
    return pts


def _checked_headings(headings, n: int) -> np.ndarray:
    try:
        h = np.asarray(headings, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise NogoError(f"headings must be numbers of radians, got {headings!r:.80}") from None
    if h.shape != (n,) or not np.isfinite(h).all():
        raise NogoError(f"headings must be {n} finite numbers of radians, got shape {h.shape}")
    return h

