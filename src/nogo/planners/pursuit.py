"""A reference controller for the paper's discrete vehicle (``method="pursuit"``): at every step, head along the
first leg of the exact shortest path from where the vehicle is, turning at most ``max_turn``.

Tried from each start as is and after k = 1 .. 4 steps of full left or full right turn (9 variants, all
batched); the first variant that reaches the goal is kept. A success is a real path of the vehicle (same
dynamics, same judge), so it proves the start feasible for the vehicle; a failure proves nothing, it only
says no path was found this way. Used as the reference of which starts *can* succeed.
"""

from __future__ import annotations


from dataclasses import dataclass, replace

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, first_disc_entry, wrap_angle
from nogo.planners.goal_graph import goal_graph
from nogo.planners.base import ConfiguredPlanner
from nogo.result import EVENTS, Plan
from nogo.scenario import Scenario, check_steps
from nogo.vehicle import Trajectories, step_vehicle, trajectory_plans

VARIANTS = [(0, 0.0)] + [(k, side) for k in range(1, 5) for side in (1.0, -1.0)]
"""(steps of full turn first, side): +1 left, -1 right."""


@dataclass(frozen=True)
class PursuitConfig:
    """Options of the pursuit controller."""

    steps: int | None = None
    """Rollout length, steps; None: the scenario's ``max_steps``."""

    def __post_init__(self) -> None:
        check_steps(self.steps)


def first_leg_headings(scenario: Scenario, positions: np.ndarray) -> np.ndarray:
    """Heading of the first leg of the exact shortest path from each position to the goal."""
    goal = np.asarray(scenario.goal, dtype=float)
    if len(scenario.zones) > 1:
        target = goal_graph(scenario.goal, scenario.zones).first_targets(positions)
        return np.arctan2(target[:, 1] - positions[:, 1], target[:, 0] - positions[:, 0])
    z = scenario.zones[0]
    c, r = np.asarray(z.center, dtype=float), z.radius
    straight = np.arctan2(goal[1] - positions[:, 1], goal[0] - positions[:, 0])
    blocked = np.isfinite(first_disc_entry(positions, np.broadcast_to(goal, positions.shape), c,
                                           r - ZONE_TOLERANCE)[:, 0])
    u, v = positions - c, goal - c
    d = np.maximum(np.linalg.norm(u, axis=1), r * (1 + 1e-12))
    # go round on the side of the smaller angle between centre->position and centre->goal
    side = np.sign(u[:, 0] * v[1] - u[:, 1] * v[0])
    side = np.where(side == 0, 1.0, side)
    base = np.arctan2(u[:, 1], u[:, 0]) + side * np.arccos(r / d)  # tangent point on the way round
    tangent = c + r * np.column_stack([np.cos(base), np.sin(base)])
    around = np.arctan2(tangent[:, 1] - positions[:, 1], tangent[:, 0] - positions[:, 0])
    return np.where(blocked, around, straight)


def pursue(scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None, n_steps: int,
           variant: tuple[int, float]) -> Trajectories:
    """Batched closed-loop rollouts of one variant on the step vehicle."""
    def controller(pos, phi, k):
        if k < variant[0]:
            return np.full(len(pos), variant[1] * scenario.max_turn)
        return np.clip(wrap_angle(first_leg_headings(scenario, pos) - phi), -scenario.max_turn, scenario.max_turn)

    return step_vehicle(scenario).drive(controller, starts, headings, n_steps)


class PursuitPlanner(ConfiguredPlanner, config=PursuitConfig, method="pursuit", rollout=True):
    """The reference controller as a planner; a rollout, judged as one (first event decides)."""

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        n_steps = self.config.steps or scenario.max_steps
        reached = EVENTS.index("reached")
        best, used, seconds = None, np.zeros(len(starts), dtype=int), 0.0
        for j, variant in enumerate(VARIANTS):
            todo = np.arange(len(starts)) if best is None else np.flatnonzero(best.events != reached)
            if len(todo) == 0:
                break
            traj = pursue(scenario, starts[todo], None if headings is None else headings[todo], n_steps, variant)
            seconds += traj.seconds
            if best is None:
                best = traj
                continue
            won = todo[traj.events == reached]
            for name in ("positions", "actions", "n_steps", "events", "event_t"):
                getattr(best, name)[won] = getattr(traj, name)[traj.events == reached]
            used[won] = j
        best = replace(best, seconds=seconds)
        return trajectory_plans(best, scenario, self.method, [{"variant": list(VARIANTS[u])} for u in used])
