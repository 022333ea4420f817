"""Planners: each has a ``method`` name and ``plan(scenario) -> Plan``; :func:`plan` runs one and judges it."""

from __future__ import annotations

import time
from typing import Any, Callable, Protocol

from nogo.errors import NogoError
from nogo.plan import Plan, judge_plan
from nogo.planners.exact import ExactConfig, ExactPlanner, exact_length, exact_lengths
from nogo.scenario import Scenario


class Planner(Protocol):
    """What every planner offers."""

    method: str

    def plan(self, scenario: Scenario) -> Plan: ...


def _ps_planner(**options: Any) -> Planner:
    from nogo.planners.ps import PSPlanner  # imports CasADi only when asked for
    return PSPlanner(**options)


def _rl_planner(**options: Any) -> Planner:
    from nogo.planners.rl import RLPlanner  # imports torch and Stable-Baselines3 only when asked for
    return RLPlanner(**options)


def _pursuit_planner(**options: Any) -> Planner:
    from nogo.planners.pursuit import PursuitPlanner
    return PursuitPlanner(**options)


PLANNERS: dict[str, Callable[..., Planner]] = {"exact": ExactPlanner, "ps": _ps_planner, "ddpg": _rl_planner,
                                               "td3": _rl_planner, "sac": _rl_planner,
                                               "pursuit": _pursuit_planner}
"""Planner factories by method name; later methods register here."""


def make_planner(method: str, **options: Any) -> Planner:
    """The planner for ``method``, built with ``options``."""
    if method not in PLANNERS:
        raise NogoError(f"unknown method {method!r}; known: {', '.join(sorted(PLANNERS))}")
    return PLANNERS[method](**options)


def plan(scenario: Scenario, method: str = "exact", planner: Planner | None = None, **options: Any) -> Plan:
    """Plan a path with ``method`` (or a given ``planner``) and re-check it with the one judge."""
    planner = planner or make_planner(method, **options)
    t0 = time.perf_counter()
    result = planner.plan(scenario)
    elapsed = time.perf_counter() - t0
    if not result.compute_seconds:
        from dataclasses import replace
        result = replace(result, compute_seconds=elapsed)
    return judge_plan(scenario, result, stop_at_goal=getattr(planner, "stops_at_goal", False))


__all__ = ["Planner", "PLANNERS", "make_planner", "plan", "ExactPlanner", "ExactConfig", "exact_length",
           "exact_lengths"]
