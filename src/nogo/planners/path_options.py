"""The options every path planner (exact, PS) shares: which vehicle drives the path, and where it ends (light:
their configs, and the CLI's flags, are built from it)."""

from __future__ import annotations

from dataclasses import dataclass

from nogo.validation import check_choice
from nogo.vehicles import Vehicle, path_vehicles, vehicle
from nogo.vehicles.base import ENDS


@dataclass(frozen=True, kw_only=True)
class PathOptions:
    """The vehicle and the end condition of a continuous path."""

    vehicle: str = "free"
    """A path vehicle (:mod:`nogo.vehicles`): ``free`` (any start heading, instant turns) or ``turn-limited``
    (starts with the start heading, at the goal by default, and turns no tighter than the turn radius)."""
    to: str = "goal"
    """End condition: ``goal`` itself, or ``neighbourhood`` (the disc of goal_radius, where rollouts end)."""

    def __post_init__(self) -> None:
        check_choice("vehicle", self.vehicle, path_vehicles())
        check_choice("to", self.to, ENDS)

    @property
    def drives(self) -> Vehicle:
        """The registered vehicle the path is planned for."""
        return vehicle(self.vehicle)

    @property
    def is_default(self) -> bool:
        """The paper's optimisers: the free vehicle to the goal itself."""
        return self.vehicle == "free" and self.to == "goal"
