"""nogo's primal-dual interior-point method (IPOPT's globalisation, in Python) whose step may follow an
ellipse arc fitted to the central path's first two derivatives: parameters, problem, KKT, steps,
restoration, the loop, and the solver.

The derivation: the docs site, `derivations/arc-search.md`."""

from nogo.solvers.interior_point.solver import ArcSearchSolver

__all__ = ["ArcSearchSolver"]
