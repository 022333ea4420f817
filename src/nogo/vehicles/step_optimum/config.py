"""The step vehicle's optimum: its options, classes and kinds of proof."""

from __future__ import annotations

from dataclasses import dataclass

from nogo.errors import NogoError
from nogo.result import EVENTS
from nogo.scenario import check_steps
from nogo.validation import check_whole
from nogo.vehicles.step_optimum.wrap_bound import WINDOWS

CLASSES = ("feasible", "infeasible", "unknown")
PROOFS = {"unreachable": "no clear path reaches the neighbourhood at all",
          "steps": "it needs more steps than allowed",
          "reachable_set": "every turn sequence fails"}
"""The kinds of infeasibility proof (``details["proof"]``), with what each shows."""
ROUNDING = 1e-9
"""Added to rho each step, relative to the coordinates: covers the float rounding of the trajectories."""
REACHED = EVENTS.index("reached")
AT_GOAL_DETAILS = {"class": "feasible", "steps": 0, "steps_lower_bound": 0, "optimal": True, "actions": (),
                   "time_to_neighbourhood": 0.0}
"""A start at the goal: feasible in 0 steps, proven."""


WHOLE_RANGES = {"max_depth": (1, 64), "max_nodes": (1, 10**8), "proof_nodes": (1, 10**8), "max_work": (1, 10**8),
                "wrap_work": (0, 10**10), "tries": (0, 1000)}
"""The range of each cap of the searches: large enough for any proof this machine could hold, small enough that
no value asks for unbounded memory."""


@dataclass(frozen=True)
class StepOptimumConfig:
    """Options of the step vehicle's reference."""

    steps: int | None = None
    """Longest path looked for, steps; None: the scenario's ``max_steps``."""
    splits: tuple[int, ...] = (4, 8, 16, 32)
    """Pieces each step's turn range is split into, tried coarse to fine until a proof closes (the finest goes
    least deep, but its narrow boxes close bounds the coarser leave open)."""
    max_depth: int = 12
    """Steps the infeasibility proof looks ahead."""
    max_nodes: int = 300_000
    """Largest number of boxes the search for fewer steps keeps at one depth; past it that round stops."""
    proof_nodes: int = 1_000_000
    """Largest number of boxes the infeasibility proof keeps at one depth, where it runs again after
    ``max_nodes`` left the answer unknown (it runs only where no path turned up); past it the proof stops and
    the answer stays unknown (more boxes close more of the tight starts beside the bounds)."""
    max_work: int = 300_000
    """Most boxes one round of the search for fewer steps (one entry of ``splits``) may examine; its rounds
    together are bounded by this times their number. The infeasibility proof is bounded by ``max_depth`` and
    ``proof_nodes`` alone."""
    wrap_work: int = 10_000_000
    """Most boxes the wrap bound (:mod:`nogo.vehicles.step_optimum.wrap_bound`) may examine for a start whose
    step count the search left one or more above its bound, all its windows together (about 10 microseconds
    each); 0: not tried."""
    wrap_windows: tuple[int, ...] = WINDOWS
    """Links in the wrap bound's windows, tried in turn until one proves (each alone, then with the path's
    first link where the start heading keeps it off the free path): each more proves more (4 links prove
    (360, 460) and (40, 320) on the paper grid, which 3 cannot) but costs more boxes (give ``wrap_work``
    enough for windows of 5 or more)."""
    tries: int = 8
    """Local optimisations of the turns (SLSQP, from the path found and perturbations of it) tried for each
    step fewer than the path found, before the search over boxes; 0: none."""
    classes_only: bool = False
    """Decide the class only (feasible with the first path found, infeasible with its proof, unknown): no
    search for fewer steps. The step count is then an upper bound, proven optimal only where it meets the
    lower bound. Much faster from headings far from the exact path's, where the bound is loose."""

    def __post_init__(self) -> None:
        check_steps(self.steps)
        for name, high in (("splits", 1024), ("wrap_windows", 9)):
            values = getattr(self, name)
            if not isinstance(values, (tuple, list)) or not values or len(values) > 16:
                raise NogoError(f"{name} must name 1 to 16 whole numbers, got {values!r}")
            for k in values:
                check_whole(name, k, high=high)
        for name, (low, high) in WHOLE_RANGES.items():
            check_whole(name, getattr(self, name), low, high)
        if not isinstance(self.classes_only, bool):
            raise NogoError(f"classes_only must be True or False, got {self.classes_only!r}")


STEP_MAX_ZONES = 500
"""The most zones the step optimum (and the agents, whose training asks it) plans among: its searches test
every zone for each of up to a million boxes a depth (500 zones: seconds; 1,000, where the vehicle cannot get
through: minutes)."""


def check_step_zones(scenario, what: str) -> None:
    """Refuse ``what`` on a scenario with more zones than :data:`STEP_MAX_ZONES`."""
    if len(scenario.zones) > STEP_MAX_ZONES:
        raise NogoError(f"zones: {what} takes at most {STEP_MAX_ZONES} zones and the scenario has "
                        f"{len(scenario.zones)}: use fewer zones")
