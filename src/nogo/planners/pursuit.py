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

from nogo.geometry import wrap_angle
from nogo.planners.base import ConfiguredPlanner
from nogo.result import EVENTS, Plan
from nogo.scenario import Scenario, check_steps
from nogo.shortest.goal_graph import first_leg_headings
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
