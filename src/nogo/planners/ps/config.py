"""Options of the pseudo-spectral planner (no CasADi needed to read them: the CLI builds its flags here)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Literal

from nogo.errors import NogoError
from nogo.planners.path_options import PathOptions
from nogo.result import Plan
from nogo.solvers import SOLVERS
from nogo.validation import check_choice, check_number, check_whole

SPEED_MODELS = ("fixed", "max")
INITS = ("exact", "grid", "straight")
ORACLES = ("exact", "none")
"""What PS may take from the exact planner (:attr:`PSConfig.oracle`)."""
MESHES = ("route", "guess")
CLEARANCE_MAX = 0.01
"""The largest clearance (see :attr:`PSConfig.clearance`)."""


WHOLE_RANGES = {"n_intervals": (1, 500), "n_nodes": (3, 100), "max_refinements": (0, 100),
                "max_iter": (1, 1_000_000), "dense": (2, 100_000)}
"""The range of each whole-number option: the mesh (at most 50,000 nodes) and the solver's iterations bounded,
so that no value asks for unbounded memory or time."""
NUMBER_LIMITS = {"u_max_factor": 1e3, "max_seconds": 86_400.0, "tol": 1.0, "clearance": CLEARANCE_MAX}
"""The largest value of each positive option (the time limit at most a day)."""


@dataclass(frozen=True)
class PSConfig(PathOptions):
    """Options of the pseudo-spectral planner."""

    speed: Literal["fixed", "max"] = "fixed"
    """Speed model: ``fixed`` (|V| = speed at every node, Fig. 9a) or ``max`` (|V| <= speed, |U| <= u_max)."""
    n_intervals: int = 4
    """Mesh intervals N_I (before refinement); an exact guess with more legs gets one interval per leg, a Plan
    as the guess as many as the exact route has legs."""
    n_nodes: int = 8
    """LGL nodes per interval N_i."""
    init: Literal["exact", "grid", "straight"] | Plan = "exact"
    """Initial guess: ``exact`` (the exact planner's route; with ``oracle="none"``, ``grid``), ``grid`` (the
    shortest path over a coarse grid, shortened: :mod:`nogo.planners.ps.grid_guess`), ``straight`` (a detour
    each side of the first zone in the way, the better kept) or a Plan whose points are resampled onto the
    mesh."""
    oracle: Literal["exact", "none"] = "exact"
    """What PS may take from the exact planner: ``exact``, its route as the ``exact`` guess, as the route the
    first mesh follows, as the side a Plan guess is held to and as the fallback; ``none``, nothing, as PS must
    run where no exact planner exists (the ``exact`` guess is then the ``grid`` one, the mesh follows the guess
    and a guess's side of the zones is its own)."""
    mesh: Literal["route", "guess"] = "route"
    """Where the first mesh's interval boundaries go: ``route``, at the tangent points of the exact route of the
    same vehicle to the same end (no interval then holds a jump in curvature), whatever the guess, so that
    guesses differ only in the values the solver starts from; ``guess``, along the guess itself (a straight
    line's mesh is then uniform, as without an exact planner). The exact guess is that route either way."""
    guess_as_is: bool = False
    """A Plan as the guess that is clear of the zones (an agent's rollout that reached the goal) is resampled
    as it is, a step vehicle's corners rounded; by default its vertices that clear straight segments can
    skip, passing every zone on the same side, are left out first (:func:`nogo.geometry.shortcut_polyline`):
    the same local optimum, from a guess closer to it."""
    solver: Literal[SOLVERS] = "ipopt"
    """NLP solver of the transcription: ``ipopt`` (C++), ``arcsearch`` (nogo's arc-search interior-point
    method) or ``linesearch`` (the same on the Newton line only); the same verification, refinement and failure
    reasons for all."""
    u_max_factor: float = 4.0
    """``max`` model: |U| <= u_max_factor * speed^2 / (smallest radius), four times the acceleration needed to
    follow the tightest zone at full speed, so the bound never decides the answer."""
    clearance: float = 5e-5
    """Relative margin, in (0, 0.01]: nodes keep r (1 + 4 clearance) from a centre (:attr:`node_margin`), the
    verified curve r (1 + clearance), and the returned polyline's chords stay within clearance r of the curve
    (a tolerance of the verification, not a safety distance: at 0.01 the nodes already keep 4 % farther out)."""
    max_refinements: int = 6
    """Mesh refinements allowed after a solve that cuts a zone between nodes (or, turn-limited, turns too
    tightly between them): a start heading pinned away from the path needs 4-6 halvings of its interval."""
    max_iter: int = 500
    """Solver iteration limit per solve."""
    max_seconds: float = 20.0
    """Solver wall-time limit per solve, seconds."""
    budget: float | None = None
    """Wall-clock seconds one plan may spend (None: no limit), as a planner in a control loop must: no solve
    starts once it is spent, so a plan ends within it and one solve (``max_seconds``); it returns the best
    verified answer by then, else a failed result ``over_budget``, and keeps the converged solution it was
    refining for :meth:`~nogo.planners.ps.planner.PSPlanner.replan` to go on from."""
    tol: float = 1e-7
    """Solver convergence tolerance (scaled problem)."""
    dense: int = 64
    """Points per interval at which the polynomial is checked."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_choice("solver", self.solver, SOLVERS)
        check_choice("mesh", self.mesh, MESHES)
        check_choice("oracle", self.oracle, ORACLES)
        if self.speed not in SPEED_MODELS:
            raise NogoError(f"speed must be 'fixed' or 'max', got {self.speed!r}")
        if not isinstance(self.guess_as_is, bool):
            raise NogoError(f"guess_as_is must be True or False, got {self.guess_as_is!r}")
        self._check_init()
        if self.budget is not None:
            check_number("budget", self.budget, high=NUMBER_LIMITS["max_seconds"])
        for name, (low, high) in WHOLE_RANGES.items():
            check_whole(name, getattr(self, name), low, high)
        for name, high in NUMBER_LIMITS.items():
            check_number(name, getattr(self, name), high=high)
        if self.drives.limits_turns and self.speed != "fixed":
            raise NogoError(f"the {self.vehicle} vehicle keeps its speed: use speed='fixed' with "
                            f"vehicle={self.vehicle!r}")

    @property
    def guess(self):
        """The guess PS starts from: ``init``, the ``exact`` one made ``grid`` where the oracle is not to be used."""
        return "grid" if self.init == "exact" and self.oracle == "none" else self.init

    @property
    def node_margin(self) -> float:
        """How much farther than a zone's radius, relative, the nodes keep from its centre: 4 clearance."""
        return 4 * self.clearance

    def _check_init(self) -> None:
        if not isinstance(self.init, Plan) and self.init not in INITS:
            raise NogoError(f"init must be one of {', '.join(map(repr, INITS))} or a Plan, got {self.init!r}")
        if self.guess_as_is and not isinstance(self.init, Plan):
            raise NogoError(f"guess_as_is applies to a Plan as the initial guess (an agent's rollout), not to "
                            f"init={self.init!r}")


def ps_options(config) -> dict[str, Any]:
    """The PS options of a PS config or of one that holds them (an agent + PS's), all but the guess."""
    return {f.name: getattr(config, f.name) for f in fields(PSConfig) if f.name != "init"}
