"""Random layouts: a documented, seeded distribution of scenarios for training, tuning and held-out checks.

A layout has the paper's bounds [-600, 600]^2, speed, step and turn limit; 1 to 5 zones (the number uniform)
of radius uniform in [50, 250] with centres uniform in [-450, 450]^2 (overlapping allowed); a start and a goal
uniform in the bounds, outside every zone by at least a step and at least 300 apart; and it is kept only
where the free vehicle can reach the goal. The built-in scenarios lie inside the distribution. Two streams
of seeds never meet: :data:`TUNING` for whatever is tuned or trained, :data:`HELD_OUT` for the checks of it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from nogo.errors import NogoError
from nogo.scenario import Scenario, Zone
from nogo.shortest.oracle import shortest_route
from nogo.validation import check_whole

TUNING, HELD_OUT = 0, 1
"""The two streams of seeds: a layout of stream k and seed s is drawn from ``SeedSequence([k, s])``."""
TRAINING_DRAWS = 1
"""The third word of the seed of an any-layout agent's training draws (:func:`training_rng`), so they meet no
``random_layouts`` call of either stream."""
MAX_LAYOUTS = 100_000
"""Most layouts one call draws (each costs an exact route to check it is reachable)."""


@dataclass(frozen=True)
class LayoutDistribution:
    """The distribution's parameters (the defaults are the documented ones)."""

    zones: tuple[int, int] = (1, 5)
    """Fewest and most zones."""
    radius: tuple[float, float] = (50.0, 250.0)
    """Zone radii, length units."""
    centres: float = 450.0
    """Zone centres uniform in [-centres, centres]^2."""
    separation: float = 300.0
    """Least distance between start and goal."""

    def draw(self, rng: np.random.Generator, name: str = "layout", like: Scenario | None = None) -> Scenario:
        """One layout (drawn again until it is valid and its goal reachable), with the bounds, dynamics (speed,
        step, turn limit), goal radius and episode length of ``like`` (default: the paper's)."""
        base = like or Scenario()
        (x0, x1), (y0, y1) = base.bounds
        for _ in range(10_000):
            n = int(rng.integers(self.zones[0], self.zones[1] + 1))
            zones = tuple(Zone((float(x), float(y)), float(r)) for x, y, r in zip(
                rng.uniform(-self.centres, self.centres, n), rng.uniform(-self.centres, self.centres, n),
                rng.uniform(*self.radius, n), strict=True))
            start, goal = rng.uniform([x0, y0], [x1, y1]), rng.uniform([x0, y0], [x1, y1])
            if np.linalg.norm(start - goal) < self.separation:
                continue
            clear = base.step_length
            if any(np.linalg.norm(p - z.center) <= z.radius + clear for p in (start, goal) for z in zones):
                continue
            s = replace(base, name=name, zones=zones, start=(float(start[0]), float(start[1])),
                        goal=(float(goal[0]), float(goal[1])), start_heading=None)
            if shortest_route(s) is not None:
                return s
        raise NogoError("no reachable layout drawn in 10,000 tries: the distribution is too crowded")


def random_layouts(n: int, seed: int = 0, stream: int = TUNING,
                   distribution: LayoutDistribution = LayoutDistribution(),
                   like: Scenario | None = None) -> list[Scenario]:
    """``n`` layouts of ``seed`` in ``stream`` (:data:`TUNING` or :data:`HELD_OUT`), named ``layout-<stream>-
    <seed>-<k>``, with the bounds and dynamics of ``like`` (:meth:`LayoutDistribution.draw`); the same
    arguments give the same layouts."""
    check_whole("n", n, low=0, high=MAX_LAYOUTS)
    check_whole("seed", seed, low=0)
    if stream not in (TUNING, HELD_OUT):
        raise NogoError(f"stream must be {TUNING} (tuning) or {HELD_OUT} (held out), got {stream!r}")
    rng = np.random.default_rng(np.random.SeedSequence([stream, seed]))
    return [distribution.draw(rng, f"layout-{stream}-{seed}-{k}", like) for k in range(n)]


def training_rng(seed: int) -> np.random.Generator:
    """The generator an any-layout agent's training draws its layouts from: in the :data:`TUNING` stream, apart
    from every :func:`random_layouts` call (so its evaluations, drawn by those, are layouts it never trains on)."""
    return np.random.default_rng(np.random.SeedSequence([TUNING, seed, TRAINING_DRAWS]))
