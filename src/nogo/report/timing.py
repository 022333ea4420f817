"""The paper's speed claim, measured one path at a time, the planners' calls interleaved so their ratios hold."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from nogo.planners import make_planner, plan
from nogo.rl.rollout import compiled_rollout
from nogo.scenario import Scenario


def median_seconds(fn: Callable[[], Any], repeats: int) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls, after one call that is not timed (builds, JITs)."""
    return interleaved_medians({"fn": (fn, repeats)}, 1)["fn"]


def interleaved_medians(calls: dict[str, tuple[Callable[[], Any], int]], rounds: int) -> dict[str, float]:
    """Median wall time of each ``fn()`` of ``calls`` (name: (fn, calls a round)), the calls of every name made
    in each of ``rounds`` rounds in turn, after one untimed call each (builds, JITs): so that all are measured
    over the same minutes of a machine whose speed drifts, and their ratios mean what they say."""
    for fn, _ in calls.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(rounds):
        for name, (fn, n) in calls.items():
            for _ in range(n):
                t0 = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - t0)
    return {name: statistics.median(t) for name, t in times.items()}


def one_path_speed(s: Scenario, agent, repeats: int = 15) -> dict[str, float]:
    """The paper's claim that a trained agent is hundreds of times faster than PS, checked for one path at a
    time (a vehicle plans one path, not a grid), each planner made once as a vehicle would (the agent loaded,
    PS's NLP built): median seconds of ``nogo.plan`` from the scenario's start for the agent and for PS, and
    of the agent's rollout alone (the judged path, no Plan or rewards), over ``repeats`` rounds of 10 agent
    plans, 10 rollouts and one PS plan (:func:`interleaved_medians`), and the ratios."""
    agent_planner, ps_planner = make_planner(agent.info.algo, agent=agent), make_planner("ps")
    start = np.array([s.start], dtype=float)
    m = interleaved_medians({
        "agent": (lambda: plan(s, planner=agent_planner), 10),
        "path": (lambda: compiled_rollout(agent_planner.policy, s, start, None, s.max_steps), 10),
        "ps": (lambda: plan(s, planner=ps_planner), 1)}, repeats)
    return {"agent_seconds": m["agent"], "path_seconds": m["path"], "ps_seconds": m["ps"],
            "ps_over_agent": m["ps"] / m["agent"], "ps_over_path": m["ps"] / m["path"]}
