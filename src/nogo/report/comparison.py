"""The comparison table: each experiment against its own vehicle's optimum (:mod:`nogo.reference`) and the free
vehicle's, with its grid share and compute; the smart-heading and heading-general summaries."""

from __future__ import annotations

import dataclasses
import math
import statistics
from typing import Any

import numpy as np

from nogo.geometry import winding_angles
from nogo.maps.headings import HeadingMaps, summarise
from nogo.maps.runner import MapResult
from nogo.planners import plan_many
from nogo.reference import free_reference, gap, own_reference
from nogo.report.experiments import (
    HEADINGS_GOAL,
    HEADINGS_GOAL_CRITIC,
    NO_ORACLE,
    SMART,
    STEP_MAP,
    Experiment,
    is_paper,
)
from nogo.result import Plan
from nogo.scenario import Scenario
from nogo.vehicles import Reference, vehicle


def smart_heading(experiments: list[Experiment], maps: dict[str, MapResult]) -> dict[str, dict[str, int]]:
    """Grid starts reached with the smart initial heading, of all grid starts, per planner."""
    return {e.label.removesuffix(SMART): {"reached": sum(r.success for r in maps[e.map].rows),
                                          "starts": len(maps[e.map].rows)}
            for e in experiments if e.heading is not None and e.map in maps}


def heading_general(headings: HeadingMaps, maps: dict[str, MapResult], searched: HeadingMaps | None = None,
                    critic_search: int = 0) -> dict[str, Any]:
    """The heading-general agent over the grid x headings against the step vehicle's feasible set there (all
    (start, heading) pairs, and per heading), and with the heading at the goal against the vehicle's map; the
    same with the critic search (``searched``, its maps; None: not run)."""
    def at_goal(name: str) -> dict[str, int]:  # each start headed at the goal, against the vehicle's map
        m = summarise(math.nan, maps[name], maps[STEP_MAP])
        return {"feasible": m.feasible, "reached": m.reached_feasible}

    out = {"headings": len(headings.headings), "pairs_feasible": headings.feasible,
           "pairs_reached": headings.reached_feasible, "share": headings.share,
           "unknown": sum(m.unknown for m in headings.summaries),
           "per_heading": [{"heading": m.heading, "feasible": m.feasible, "reached": m.reached_feasible}
                           for m in headings.summaries],
           "at_goal": at_goal(HEADINGS_GOAL), "critic_search": None}
    if searched is not None:
        out["critic_search"] = {"turns": critic_search, "pairs_reached": searched.reached_feasible,
                                "share": searched.share, "at_goal": at_goal(HEADINGS_GOAL_CRITIC)}
    return out


WORSE_OPTIMUM = 1e-3
"""A plan more than this above its own vehicle's optimum (relative) has settled in another local optimum: it
goes round a zone on the other side from the global optimum."""


def oracle_free(experiments: list[Experiment], maps: dict[str, MapResult], s: Scenario | None = None,
                agents: dict | None = None) -> dict[str, dict[str, Any]]:
    """For each experiment with an oracle-free twin (its label with :data:`NO_ORACLE`), over both maps: the
    share of the starts where each ends more than :data:`WORSE_OPTIMUM` above the optimum (another local
    optimum), the worst gap there, and the twin's median compute a path over the helped one's. For PS from an
    agent's rollout (with ``s`` and ``agents``), also the starts where the rollout passes a zone on the other
    side from the free vehicle's exact path (:func:`other_side`), and the twin's gaps there."""
    by_label = {e.label: e for e in experiments}
    out = {}
    for e in experiments:
        twin = by_label.get(e.label + NO_ORACLE)
        if twin is None or e.map not in maps or twin.map not in maps:
            continue
        entry = {}
        for key, m in (("oracle", maps[e.map]), ("none", maps[twin.map])):
            gaps = [r.gap for r in m.rows if r.success]
            worse = [g for g in gaps if g > WORSE_OPTIMUM]
            entry[key] = {"starts": len(m.rows), "solved": len(gaps), "worse": len(worse),
                          "worst_gap": max(gaps, default=None),
                          "median_seconds": statistics.median(r.compute_seconds for r in m.rows)}
        entry["median_ratio"] = entry["none"]["median_seconds"] / entry["oracle"]["median_seconds"]
        if e.agent and s is not None and agents and e.agent in agents:
            rows = maps[twin.map].rows
            flipped = other_side(s, agents[e.agent], np.array([[r.x, r.y] for r in rows]))
            there = [r.gap for r, f in zip(rows, flipped, strict=True) if f and r.success]
            entry["other_side"] = {"starts": int(flipped.sum()), "share": float(flipped.mean()) if len(rows) else 0.0,
                                   "solved": len(there), "median_gap": statistics.median(there) if there else None,
                                   "worst_gap": max(there, default=None)}
        out[e.label] = entry
    return out


def other_side(s: Scenario, agent, starts: np.ndarray) -> np.ndarray:
    """Per start, whether the agent's rollout (closed to the goal by a straight segment) winds round some zone's
    centre otherwise than the free vehicle's exact path, by pi or more (:func:`nogo.geometry.winding_angles`):
    a local optimiser started from it stays on that side. False where either has no path."""
    centers = np.array([z.center for z in s.zones], dtype=float).reshape(-1, 2)
    rollouts = plan_many(s, starts, agent.info.algo, agent=agent)
    exact = plan_many(s, starts, "exact")
    goal = np.asarray(s.goal, dtype=float)
    out = np.zeros(len(starts), dtype=bool)
    for k, (r, x) in enumerate(zip(rollouts, exact, strict=True)):
        if not (r.success and x.success):
            continue
        a = winding_angles(np.vstack([r.points, goal]), centers)
        b = winding_angles(np.asarray(x.points), centers)
        out[k] = bool((np.abs(a - b) >= math.pi).any())
    return out


def own_vehicle(p: Plan, own: Reference) -> dict[str, Any]:
    """How a plan compares with the optimum of the vehicle it drives: a continuous path with its vehicle's exact
    time (proven or not), a rollout with the step vehicle's fewest steps."""
    if vehicle(own.vehicle).kind == "path":
        return {"own_vehicle": own.vehicle, "own_optimum_steps": None, "steps": None, "steps_gap": None,
                "optimal_proven": None, "own_exact_time": own.time, "own_exact_proven": own.proven,
                "own_gap": gap(p.travel_time, own.time) if p.success else None}
    optimum = own.steps if own.steps is not None and own.steps == own.steps_lower_bound else None
    steps = p.details["steps"] if p.success else None
    return {"own_vehicle": own.vehicle, "own_optimum_steps": optimum, "steps": steps,
            "own_lower_bound": own.steps_lower_bound,
            "steps_gap": None if steps is None or optimum is None else steps - optimum,
            "optimal_proven": steps is not None and steps == own.steps_lower_bound}


def comparison_table(s: Scenario, experiments: list[Experiment], plans: dict[str, Plan],
                     maps: dict[str, MapResult], training: dict) -> list[dict[str, Any]]:
    """One row per experiment of the table: its travel time from the scenario's start (with its own heading
    rule); its gap to the optimum of its own vehicle (:func:`nogo.reference.own_reference`) and to the free
    vehicle's exact optimum to the same end and to the goal; the median compute per path over its map; its
    training time; its grid share, and for a rollout at the scenario's heading its share of the step
    vehicle's feasible starts."""
    goal_time = free_reference(s, "exact")[0].time
    feasible = {(r.ix, r.iy) for r in maps[STEP_MAP].rows if r.class_ == "feasible"} if STEP_MAP in maps else set()
    rows = []
    for e in experiments:
        if not e.in_table:
            continue
        p = plans[e.label]
        start = s if e.heading is None else dataclasses.replace(s, start_heading=e.heading)
        own = own_reference(start, e.method, e.options)[0]
        free = free_reference(s, e.method, e.options)[0]
        m = maps.get(e.map or "")
        per_path = statistics.median(r.compute_seconds for r in m.rows) if m else p.compute_seconds
        reached = {(r.ix, r.iy) for r in m.rows if r.success} if m else set()
        share = len(reached & feasible) / len(feasible) if e.rollout and m and e.heading is None and feasible \
            else None
        rows.append({
            **own_vehicle(p, own), "vehicle_feasible_share": share,
            "method": e.label, "success": p.success, "travel_time": p.travel_time if p.success else None,
            "reference": f"exact to the {free.to}", "exact_time": free.time,
            "gap": gap(p.travel_time, free.time) if p.success else None,
            "gap_to_goal_optimum": gap(p.travel_time, goal_time) if p.success else None,
            "compute_seconds_per_path": per_path,
            "training_seconds": training[e.agent]["wall_seconds"] if e.agent else 0.0,
            "grid_success": m.success_rate if m else None,
            "paper": e.paper if is_paper(s) else "",
        })
    return rows
