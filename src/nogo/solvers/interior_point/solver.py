"""The arc-search interior-point solver (``arcsearch``) and its line-search twin (``linesearch``) behind the one
call of :mod:`nogo.solvers.base`.

The derivation: the docs site, `derivations/arc-search.md`."""

from __future__ import annotations

import math

import numpy as np

from nogo.solvers.base import (
    NLPResult,
    SolverOptions,
)
from nogo.solvers.interior_point.kkt import _blas, _KKTStructure
from nogo.solvers.interior_point.loop import Solve
from nogo.solvers.interior_point.parameters import BLAS_THREADS
from nogo.solvers.interior_point.problem import _Derivatives, _Problem


class ArcSearchSolver:
    """The interior-point method of the module docstring on one NLP; ``arc=False`` steps on the Newton line."""

    def __init__(self, nlp: dict, options: SolverOptions, arc: bool = True):
        self.d = _Derivatives(nlp)
        self.options = options
        self.arc = arc
        self._structures: dict = {}

    def _structure(self, free: np.ndarray, eq: np.ndarray) -> _KKTStructure:
        key = (free.tobytes(), eq.tobytes())
        if key not in self._structures:
            self._structures = {key: _KKTStructure(self.d, free, eq)}
        return self._structures[key]

    def __call__(self, x0, p, lbx, ubx, lbg, ubg, lam_x0=None, lam_g0=None) -> NLPResult:
        p = np.asarray(p, float).ravel() if p is not None else np.zeros(0)
        lbx, ubx = np.asarray(lbx, float).ravel(), np.asarray(ubx, float).ravel()
        lbg, ubg = np.asarray(lbg, float).ravel(), np.asarray(ubg, float).ravel()
        if np.any(lbx > ubx) or np.any(lbg > ubg):
            return NLPResult(np.asarray(x0, float), None, None, math.nan, "Invalid_Bounds", 0, False)
        fixed = lbx == ubx
        free = np.flatnonzero(~fixed)
        eq = lbg == ubg
        ineq = np.flatnonzero(~eq)
        prob = _Problem(free, fixed, eq, ineq, np.concatenate([lbx[free], lbg[ineq]]),
                        np.concatenate([ubx[free], ubg[ineq]]), lbg)
        x = np.clip(np.asarray(x0, float).ravel(), lbx, ubx)
        x[fixed] = lbx[fixed]
        kkt, opt = self._structure(free, eq), self.options
        with _blas().limit(limits=BLAS_THREADS, user_api="blas"):
            return Solve(self.d, self.arc, prob, kkt, x, p, lam_x0, lam_g0, opt).run()
