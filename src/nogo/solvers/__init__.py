"""Solvers of smooth nonlinear programs in CasADi's form: min f(x, p) s.t. lbg <= g(x, p) <= ubg,
lbx <= x <= ubx.

Light on import (the CLI reads ``SOLVERS`` for its choices); the solvers themselves need CasADi and scipy:
``from nogo.solvers.base import make_solver``.

- ``ipopt``: IPOPT through ``casadi.nlpsol`` (C++).
- ``arcsearch``: nogo's primal-dual interior-point method (IPOPT's globalisation, in Python) whose step may
  follow an ellipse arc fitted to the first and second derivatives of the central path (Yang; Yamashita,
  Iida & Yang), in :mod:`nogo.solvers.arcsearch`.
- ``linesearch``: the same code stepping on the Newton line only: the baseline that isolates what the arc
  buys.
"""

SOLVERS = ("ipopt", "arcsearch", "linesearch")
"""NLP solvers by name."""

__all__ = ["SOLVERS"]
