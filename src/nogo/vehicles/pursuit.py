"""The pursuit controller of the step vehicle: at every step, head along the first leg of the exact shortest
path from where the vehicle is, turning at most ``max_turn``.

Tried from each start as is and after k = 1 .. 4 steps of full left or full right turn (9 variants, all
batched); the first variant that reaches the goal is kept. A success is a real path of the vehicle (same
dynamics, same judge), so it proves the start feasible for the vehicle; a failure proves nothing.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from nogo.geometry import wrap_angle
from nogo.result import EVENTS, Plan
from nogo.scenario import Scenario
from nogo.shortest.goal_graph import first_leg_headings
from nogo.vehicles.step import Trajectories, step_vehicle, trajectory_plans

VARIANTS = [(0, 0.0)] + [(k, side) for k in range(1, 5) for side in (1.0, -1.0)]
"""(steps of full turn first, side): +1 left, -1 right."""


def pursue(scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None, n_steps: int,
           variant: tuple[int, float]) -> Trajectories:
    """Batched closed-loop rollouts of one variant on the step vehicle."""
    def controller(pos, phi, k):
        if k < variant[0]:
            return np.full(len(pos), variant[1] * scenario.max_turn)
        return np.clip(wrap_angle(first_leg_headings(scenario, pos) - phi), -scenario.max_turn, scenario.max_turn)

    return step_vehicle(scenario).drive(controller, starts, headings, n_steps)


def pursuit_plans(scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None, n_steps: int,
                  method: str = "pursuit") -> list[Plan]:
    """The first variant's rollout that reaches the goal from each start (else the plain one's), as plans."""
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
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
    return trajectory_plans(best, scenario, method, [{"variant": list(VARIANTS[u])} for u in used])
