"""The one call every NLP solver answers (made by :func:`nogo.solvers.make_solver`):
``solver(x0, p, lbx, ubx, lbg, ubg, lam_x0, lam_g0)`` -> :class:`NLPResult`.

Multipliers follow CasADi's sign convention: at a solution grad f + J^T lam_g + lam_x = 0, with lam_g > 0
where a constraint's upper bound is active and < 0 where its lower bound is, and the same for lam_x; so the
multipliers of one solver warm-start another.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""Statuses taken as converged (IPOPT's names, which nogo's own solvers use too)."""
JACOBIAN_REGULARIZATION, JACOBIAN_REGULARIZATION_POWER = 1e-4, 0.25
"""Constraint regularisation dc = 1e-4 mu^(1/4) of the KKT matrix, at every iteration by every solver
(IPOPT's ``perturb_always_cd``): the transcription's rows are dependent wherever an interval is straight."""


@dataclass(frozen=True)
class NLPResult:
    """The answer of one solve."""

    x: np.ndarray
    lam_x: np.ndarray | None
    lam_g: np.ndarray | None
    f: float
    status: str
    """The solver's own status, e.g. ``Solve_Succeeded``, ``Maximum_Iterations_Exceeded``."""
    iterations: int
    converged: bool


class NLPSolver(Protocol):
    def __call__(self, x0: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray,
                 ubg: np.ndarray, lam_x0: np.ndarray | None = None,
                 lam_g0: np.ndarray | None = None) -> NLPResult: ...


@dataclass(frozen=True)
class SolverOptions:
    """What every solver is told: limits, tolerance and how good the starting point is."""

    max_iter: int = 500
    max_seconds: float = 20.0
    tol: float = 1e-7
    """Convergence tolerance on the scaled optimality error."""
    warm: bool = False
    """The starting point is close to a solution (an exact path, an earlier solve): start with a small
    barrier parameter and keep the point where it is."""
    warm_multipliers: bool = False
    """The multipliers given are a solution's (a primal-dual warm start)."""
