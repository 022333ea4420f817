"""A no-go zone: a disc that may move at constant velocity and appear at a time, and its ``[[zones]]`` table."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

Point = tuple[float, float]


@dataclass(frozen=True)
class Zone:
    """A circular no-go zone: entering its open disc is a mission failure. It may move (``velocity``) and
    appear (``appears_at``): a zone is at ``center + velocity t`` at time t and exists from ``appears_at`` on."""

    center: Point
    """Centre of the disc at time 0, length units."""
    radius: float
    """Radius of the disc, length units (> 0)."""
    velocity: Point = (0.0, 0.0)
    """Constant velocity of the centre, length units per second."""
    appears_at: float = 0.0
    """Time from which the zone exists (and is known), seconds (>= 0)."""

    @property
    def dynamic(self) -> bool:
        """Whether it moves or appears later: the judge then decides it against its motion, step by step."""
        return self.velocity != (0.0, 0.0) or self.appears_at > 0.0

    def center_at(self, t: float) -> Point:
        """Its centre at time ``t``."""
        return (self.center[0] + self.velocity[0] * t, self.center[1] + self.velocity[1] * t)


def zone_dict(z: Zone) -> dict[str, Any]:
    """A zone as its ``[[zones]]`` table (a static zone's without the motion keys)."""
    out: dict[str, Any] = {"center": list(z.center), "radius": z.radius}
    if z.velocity != (0.0, 0.0):
        out["velocity"] = list(z.velocity)
    if z.appears_at:
        out["appears_at"] = z.appears_at
    return out
