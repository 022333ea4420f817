"""What a planner sees in closed loop at time t: the zones that exist by then, where they are then, and (to a
planner that predicts) how they move, from the vehicle's position and heading."""

from __future__ import annotations

import math

import numpy as np

from nogo.scenario import Scenario, replace_unchecked
from nogo.zone import Zone


def snapshot(scenario: Scenario, t: float, position: np.ndarray, heading: float, predictive: bool,
             grow: bool = False) -> Scenario:
    """The scenario as known at time ``t``, from ``position`` and ``heading``, its clock restarted at 0: the
    zones with ``appears_at <= t`` at their centres at ``t``, with their velocities where ``predictive``
    (else frozen there). ``grow``: each zone's radius grown by the sag of a step's chord on it
    (:func:`chord_margin`), for a path that a vehicle follows a step ahead (the step vehicle chord by chord,
    the turn-limited one by pure pursuit of the point a step ahead)."""
    zones = []
    for z in scenario.zones:
        if z.appears_at > t:
            continue
        c, r = z.center_at(t), z.radius
        if grow:  # never over the vehicle or the goal: a planner must start and end outside what it is given
            room = min(math.dist(position, c), math.dist(scenario.goal, c))
            r = max(r, min(r + chord_margin(scenario, r), GROWN_GAP * room))
        zones.append(Zone(c, r, z.velocity if predictive else (0.0, 0.0)))
    return replace_unchecked(scenario, start=(float(position[0]), float(position[1])), start_heading=float(heading),
                             zones=tuple(zones))


GROWN_GAP = 0.999
"""A grown zone keeps at most this share of the vehicle's and the goal's distance from the centre (PS pins its
first and last nodes there, and keeps its nodes a little outside each radius)."""


def chord_margin(scenario: Scenario, radius: float) -> float:
    """:data:`CHORD_SAFETY` times how far a chord of one step (``speed dt``) strays inside a path that keeps
    ``radius`` from a centre (at most L^2 / (8 radius) for a chord L of a curve no more curved than that
    circle): the vehicle's chords start on the path only where its turn limit lets it aim there."""
    return CHORD_SAFETY * scenario.step_length ** 2 / (8.0 * radius)


CHORD_SAFETY = 4.0
"""Four sags: the vehicle also lags a path that turns faster than it can (the docs' closed-loop page)."""


def goal_covered(snap: Scenario) -> bool:
    """Whether a zone of the snapshot, where it is now, covers the goal (a planner blind to motion has then
    nothing to plan towards until it moves off)."""
    return any(math.dist(snap.goal, z.center) <= z.radius for z in snap.zones)
