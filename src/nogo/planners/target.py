"""What a path planner for a continuous path drives and where it stops: the options the exact and the
pseudo-spectral planners share (light: their configs, and the CLI's flags, are built from it)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from nogo.checks import check_choice

CONTINUOUS_VEHICLES = ("free", "turn-limited")
"""``free``: any start heading, instant turns; ``turn-limited``: the start heading given, curvature at most
1 / turn radius (a Dubins car)."""
ENDS = ("goal", "neighbourhood")
"""Where a path ends: at the goal, or on entering its neighbourhood (the disc of ``goal_radius``)."""


@dataclass(frozen=True, kw_only=True)
class PathTarget:
    """The vehicle and the end condition of a continuous path."""

    vehicle: Literal["free", "turn-limited"] = "free"
    """``free``: any start heading, instant turns; ``turn-limited``: starts with the start heading (at the goal
    by default) and turns no tighter than the scenario's turn radius."""
    to: Literal["goal", "neighbourhood"] = "goal"
    """End condition: the goal itself, or its neighbourhood (the disc of goal_radius, where rollouts end)."""

    def __post_init__(self) -> None:
        check_choice("vehicle", self.vehicle, CONTINUOUS_VEHICLES)
        check_choice("to", self.to, ENDS)

    @property
    def is_default(self) -> bool:
        """The paper's optimisers: the free vehicle to the goal itself."""
        return self.vehicle == "free" and self.to == "goal"
