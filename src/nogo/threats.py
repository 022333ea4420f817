"""Random threat scenarios: random layouts (:mod:`nogo.layouts`) whose zones move and to which threats pop up,
seeded, in the layouts' two streams.

Each zone of a drawn layout moves with probability 1/2, at a speed uniform in [0, the vehicle's] in a
direction uniform in [0, 2 pi). Then 0 or 1 pop-up zones (equally likely), of radius uniform in [50, 150],
appear at a time uniform in [0.5 s, half the straight line's time], centred ahead of a vehicle on the straight
line: where it would be 0.5-2 s after the appearance, moved off the line by up to 100 either way. A pop-up
is drawn again (at most 100 times, else left out) until every vehicle could still turn away from it once it
is known (:func:`reaction_distance`): one that no planner without foresight could avoid measures luck, not
planning. A scenario is kept only where a witness path (:func:`witness`) reaches the goal clear of every
zone's motion, so each is reachable by a path that a second method found.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from nogo.errors import NogoError
from nogo.layouts import HELD_OUT, TUNING, LayoutDistribution
from nogo.result import judge_paths
from nogo.scenario import Scenario, replace_unchecked
from nogo.shortest.oracle import shortest_route
from nogo.shortest.routes import sample_route
from nogo.validation import check_whole
from nogo.zone import Zone

THREAT_DRAWS = 2
"""The third word of a threat scenario's seed, so its draws meet no layout's."""
MAX_SCENARIOS = 10_000
"""Most threat scenarios one call draws (each costs a witness search)."""
POPUP_DRAWS = 100
"""Draws of one pop-up before it is left out."""
WITNESS_GRID = 25
"""Waypoints per side of the bounds that the witness search tries."""


@dataclass(frozen=True)
class ThreatDistribution:
    """The distribution's parameters (the defaults are the documented ones)."""

    layout: LayoutDistribution = LayoutDistribution()
    moving_share: float = 0.5
    """Chance that a zone of the layout moves."""
    top_speed: float = 1.0
    """Zone speeds uniform in [0, top_speed x the vehicle's speed]."""
    popups: tuple[int, int] = (0, 1)
    """Fewest and most pop-up zones."""
    popup_radius: tuple[float, float] = (50.0, 150.0)
    popup_lead: tuple[float, float] = (0.5, 2.0)
    """How long after its appearance a vehicle on the straight line would reach a pop-up's centre, seconds."""
    popup_offset: float = 100.0
    """Largest distance of a pop-up's centre from the straight line."""

    def draw(self, rng: np.random.Generator, name: str = "threats", like: Scenario | None = None) -> Scenario:
        """One threat scenario (drawn again until a witness reaches its goal)."""
        for _ in range(1_000):
            base = self.layout.draw(rng, name, like)
            zones = [self._moved(rng, z, base.speed) for z in base.zones]
            start, goal = np.asarray(base.start), np.asarray(base.goal)
            line = goal - start
            straight = float(np.linalg.norm(line)) / base.speed
            for _ in range(int(rng.integers(self.popups[0], self.popups[1] + 1))):
                popup = self._popup(rng, base, start, line, straight)
                if popup is not None:
                    zones.append(popup)
            if any(math.dist(base.goal, z.center) <= z.radius + base.step_length for z in zones[len(base.zones):]):
                continue
            s = replace(base, zones=tuple(zones))
            if witness(s) is not None:
                return s
        raise NogoError("no threat scenario with a witness drawn in 1,000 tries: the distribution is too crowded")

    def _popup(self, rng: np.random.Generator, base: Scenario, start: np.ndarray, line: np.ndarray,
               straight: float) -> Zone | None:
        """One pop-up that every vehicle could turn away from once it is known; None after 100 draws."""
        normal = np.array([-line[1], line[0]]) / np.linalg.norm(line)
        for _ in range(POPUP_DRAWS):
            at = float(rng.uniform(0.5, max(0.5, straight / 2)))
            along = min((at + rng.uniform(*self.popup_lead)) / straight, 1.0)
            c = start + along * line + rng.uniform(-self.popup_offset, self.popup_offset) * normal
            r = float(rng.uniform(*self.popup_radius))
            if np.linalg.norm(c - start) - r >= base.speed * at + reaction_distance(base, r):
                return Zone((float(c[0]), float(c[1])), r, appears_at=round(at, 6))
        return None

    def _moved(self, rng: np.random.Generator, z: Zone, speed: float) -> Zone:
        if rng.uniform() >= self.moving_share:
            return z
        v, angle = rng.uniform(0.0, self.top_speed * speed), rng.uniform(0.0, 2 * math.pi)
        return replace(z, velocity=(float(v * math.cos(angle)), float(v * math.sin(angle))))


def random_threats(n: int, seed: int = 0, stream: int = TUNING,
                   distribution: ThreatDistribution = ThreatDistribution(),
                   like: Scenario | None = None, progress=None) -> list[Scenario]:
    """``n`` threat scenarios of ``seed`` in ``stream``, named ``threats-<stream>-<seed>-<k>``; the same
    arguments give the same scenarios. ``progress(done, n)`` after each."""
    check_whole("n", n, low=0, high=MAX_SCENARIOS)
    check_whole("seed", seed, low=0)
    if stream not in (TUNING, HELD_OUT):
        raise NogoError(f"stream must be {TUNING} (tuning) or {HELD_OUT} (held out), got {stream!r}")
    rng = np.random.default_rng(np.random.SeedSequence([stream, seed, THREAT_DRAWS]))
    out = []
    for k in range(n):
        out.append(distribution.draw(rng, f"threats-{stream}-{seed}-{k}", like))
        if progress is not None:
            progress(k + 1, n)
    return out


def reaction_distance(scenario: Scenario, radius: float) -> float:
    """How far from a zone of ``radius``'s edge a vehicle must be when the zone appears to turn away from it
    whatever its heading: one step before the next decision sees it, then a turn at the vehicle's tightest
    radius R, which clears a zone dead ahead from sqrt(r^2 + 2 R r) - r on."""
    turn = scenario.turning_radius
    return scenario.step_length + math.sqrt(radius * radius + 2.0 * turn * radius) - radius


def witness(scenario: Scenario) -> np.ndarray | None:
    """The fastest of a brute force's free-vehicle paths that reaches the goal clear of every zone's motion
    (at the scenario's speed from time 0): the straight line, the line through one waypoint of a
    ``WITNESS_GRID`` square grid of the bounds, and the exact routes round the zones where they are at time 0
    and round those that stand still; None where none is clear."""
    start, goal = np.asarray(scenario.start, float), np.asarray(scenario.goal, float)
    (x0, x1), (y0, y1) = scenario.bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, WITNESS_GRID), np.linspace(y0, y1, WITNESS_GRID))
    paths = [np.array([start, goal])] + [np.array([start, w, goal]) for w in np.column_stack([gx.ravel(), gy.ravel()])]
    for zones in ([Zone(z.center, z.radius) for z in scenario.zones], [z for z in scenario.zones if not z.dynamic]):
        inside = any(math.dist(p, z.center) <= z.radius for p in (scenario.start, scenario.goal) for z in zones)
        route = shortest_route(replace_unchecked(scenario, zones=tuple(zones))) if zones and not inside else None
        if route is not None:
            paths.append(sample_route(route, scenario.speed, 0.05)[0])
    verdicts = judge_paths(scenario, paths, stop_at_goal=False)
    clear = [p for p, v in zip(paths, verdicts, strict=True) if v.success]
    if not clear:
        return None
    return min(clear, key=lambda p: float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()))
