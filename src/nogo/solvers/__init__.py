"""Solvers of smooth nonlinear programs in CasADi's form: min f(x, p) s.t. lbg <= g(x, p) <= ubg,
lbx <= x <= ubx, behind one call, :func:`make_solver`, and one registry, :data:`SOLVERS`.

Light on import (the CLI reads ``SOLVERS`` for its choices); a solver's module, which needs CasADi and scipy,
is imported when one is made. The call and the result every solver shares are in :mod:`nogo.solvers.base`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from nogo.solvers.base import NLPSolver, SolverOptions

_REGISTRY: dict[str, tuple[str, dict[str, Any]]] = {
    "ipopt": ("nogo.solvers.ipopt:IpoptSolver", {}),
    "arcsearch": ("nogo.solvers.interior_point:ArcSearchSolver", {"arc": True}),
    "linesearch": ("nogo.solvers.interior_point:ArcSearchSolver", {"arc": False}),
}
"""Each solver's class (``module:Class``, imported when used) and the keywords it is made with: ``ipopt``,
IPOPT through ``casadi.nlpsol``; ``arcsearch``, nogo's interior-point method whose step may follow an ellipse
arc fitted to the central path's first two derivatives; ``linesearch``, the same code on the Newton line, the
baseline that isolates what the arc buys."""

SOLVERS = tuple(_REGISTRY)
"""NLP solvers by name."""


def make_solver(name: str, nlp: dict, options: SolverOptions) -> NLPSolver:
    """A solver of ``nlp`` (CasADi's dict of SX ``x``, ``p``, ``f``, ``g``) by name."""
    if name not in _REGISTRY:
        raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {name!r}")
    target, keywords = _REGISTRY[name]
    module, _, cls = target.partition(":")
    return getattr(importlib.import_module(module), cls)(nlp, options, **keywords)


__all__ = ["SOLVERS", "make_solver"]
