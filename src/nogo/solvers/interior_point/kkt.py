"""The condensed KKT matrix: its sparsity, its factorisation through the primal Schur complement (dense Cholesky,
exact inertia) or sparse LU, and the BLAS threads a solve uses."""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack
from scipy.sparse.linalg import splu
from threadpoolctl import ThreadpoolController

from nogo.solvers.interior_point.parameters import REFINE_TOL, REFINEMENTS, SCHUR_MAX
from nogo.solvers.interior_point.problem import _Derivatives


class _KKTStructure:
    """The sparsity of the condensed KKT matrix for one pattern of fixed variables and equality rows, and its
    assembly from the Hessian's and Jacobian's nonzeros."""

    def __init__(self, d: _Derivatives, free: np.ndarray, eq: np.ndarray):
        col_of = np.full(d.nx, -1)
        col_of[free] = np.arange(free.size)
        ineq = np.flatnonzero(~eq)
        n_free, n_slack = free.size, ineq.size
        nw = n_free + n_slack
        n = nw + d.ng
        # slots: Hessian (free x free), diagonal of w, Jacobian and its transpose, slack -1 entries, -dc diagonal
        h_keep = (col_of[d.hess_rows] >= 0) & (col_of[d.hess_cols] >= 0)
        j_keep = col_of[d.jac_cols] >= 0
        hr, hc = col_of[d.hess_rows[h_keep]], col_of[d.hess_cols[h_keep]]
        jr, jc = nw + d.jac_rows[j_keep], col_of[d.jac_cols[j_keep]]
        sr, sc = nw + ineq, n_free + np.arange(n_slack)
        diag_w, diag_c = np.arange(nw), np.arange(nw, n)
        rows = np.concatenate([hr, diag_w, jr, jc, sr, sc, diag_c])
        cols = np.concatenate([hc, diag_w, jc, jr, sc, sr, diag_c])
        keys = cols.astype(np.int64) * n + rows
        unique = np.unique(keys)
        self.slot = np.searchsorted(unique, keys)
        self.indices = (unique % n).astype(np.int32)
        self.indptr = np.searchsorted(unique // n, np.arange(n + 1)).astype(np.int32)
        self.nnz, self.n, self.nw, self.ng, self.n_free, self.n_slack = unique.size, n, nw, d.ng, n_free, n_slack
        self.h_keep, self.j_keep = h_keep, j_keep
        self.h_rows, self.h_cols, self.j_cols = hr, hc, jc
        self.jac_rows = d.jac_rows[j_keep]
        # equality rows of fixed variables only (e.g. |V|^2 = 1 at a pinned start velocity): their Jacobian row
        # is empty, which would make the KKT matrix singular; a unit diagonal keeps their multiplier at 0
        touched = np.zeros(d.ng, dtype=bool)
        touched[self.jac_rows] = True
        self.constant_rows = eq & ~touched
        self.w_flat, self.diag_flat = hr * nw + hc, np.arange(nw) * (nw + 1)
        # J's nonzeros (the Jacobian's, then the slacks' -1), and the pairs of them in one row
        e_row = np.concatenate([jr - nw, ineq])
        e_col = np.concatenate([jc, n_free + np.arange(n_slack)])
        self.j_flat = e_row * nw + e_col
        order = np.argsort(e_row, kind="stable")
        starts = np.searchsorted(e_row[order], np.arange(d.ng + 1))
        pairs = [np.stack(np.meshgrid(order[a:b], order[a:b], indexing="ij")).reshape(2, -1)
                 for a, b in itertools.pairwise(starts) if b > a]
        self.pair_a, self.pair_b = np.concatenate(pairs, axis=1) if pairs else np.zeros((2, 0), dtype=np.int64)
        self.pair_row = e_row[self.pair_a]
        self.pair_flat = e_col[self.pair_a] * nw + e_col[self.pair_b]

    def matrix(self, hess_nz, jac_nz, diag, delta_c) -> sp.csc_matrix:
        """The condensed KKT matrix (both triangles)."""
        jac = jac_nz[self.j_keep]
        values = np.concatenate([hess_nz[self.h_keep], diag, jac, jac, -np.ones(2 * self.n_slack),
                                 -(delta_c + self.constant_rows)])
        data = np.bincount(self.slot, weights=values, minlength=self.nnz)
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def dense_blocks(self, hess_nz, jac_nz, diag, delta_c) -> tuple:
        """W = H + diag (nw x nw), J (ng x nw) and D = dc + unit rows (ng), dense: the blocks of
        :meth:`matrix`'s K = [[W, J^T], [J, -D]]; and the Schur complement W + J^T D^-1 J, summed over the
        pairs of nonzeros that share a row of J."""
        nw = self.nw
        w = np.zeros(nw * nw)
        w[self.w_flat] = hess_nz[self.h_keep]
        w[self.diag_flat] += diag
        values = np.concatenate([jac_nz[self.j_keep], -np.ones(self.n_slack)])
        j = np.zeros(self.ng * nw)
        j[self.j_flat] = values
        d = delta_c + self.constant_rows
        schur = w + np.bincount(self.pair_flat, weights=values[self.pair_a] * values[self.pair_b] / d[self.pair_row],
                                minlength=nw * nw)
        return w.reshape(nw, nw), j.reshape(self.ng, nw), d, schur.reshape(nw, nw)

    def factor(self, hess_nz, jac_nz, diag, delta_c) -> _Factor:
        """The factorisation of :meth:`matrix`'s K."""
        return _Factor(self, hess_nz, jac_nz, diag, delta_c)

    def curvature(self, hess_nz, dw) -> float:
        """dw^T H dw over the free variables, from the Hessian's nonzeros (slacks have no curvature)."""
        return float((hess_nz[self.h_keep] * dw[self.h_rows] * dw[self.h_cols]).sum())

    def jacobian_transpose_times(self, jac_nz, y) -> np.ndarray:
        """J^T y over the free variables, from the Jacobian's nonzeros (no matrix is built)."""
        return np.bincount(self.j_cols, weights=jac_nz[self.j_keep] * y[self.jac_rows], minlength=self.n_free)


class _Factor:
    """One factorisation of a KKT matrix K = [[W, J^T], [J, -D]] (W = H + Sigma + dw I, D = diag(dc + unit
    rows) > 0): ``solve(rhs)``, and ``inertia_ok``, whether K has nw positive and ng negative eigenvalues
    (None: not known, the caller tests the curvature instead).

    Up to ``SCHUR_MAX`` columns of W, the primal Schur complement S = W + J^T D^-1 J (dense, Cholesky): since
    -D is negative definite, K is congruent to diag(S, -D) (Sylvester's law of inertia), so K's inertia is
    right exactly when S is positive definite, which its Cholesky factorisation decides; and K x = r solves as
    S x_w = r_w + J^T D^-1 r_c, x_c = D^-1 (J x_w - r_c), refined twice against K (J^T J / dc is large when dc
    is small: alone, the solve's residual reached 1e-3 relative on PS matrices; after two refinements at most
    3e-9, median 2e-12; a refinement stops once the residual is REFINE_TOL of the right-hand side). Larger:
    SuperLU on K, no inertia."""

    def __init__(self, structure: _KKTStructure, hess_nz, jac_nz, diag, delta_c, blocks: tuple | None = None):
        self.nw = structure.nw
        self.ok = True
        self._args = (structure, hess_nz, jac_nz, diag, delta_c)
        if structure.nw <= SCHUR_MAX:
            self._w, self._j, self._d, self._schur = blocks or structure.dense_blocks(hess_nz, jac_nz, diag, delta_c)
            self._c, info = lapack.dpotrf(self._schur, lower=1, clean=0)
            self.inertia_ok = self.ok = info == 0
            self._dense = True
        else:
            self._dense, self.inertia_ok = False, None
            try:
                self._splu = splu(structure.matrix(hess_nz, jac_nz, diag, delta_c))
            except RuntimeError:  # exactly singular
                self.ok = False

    def shifted(self, delta: float) -> _Factor:
        """The factorisation of this K with ``delta`` added to W's diagonal (the inertia correction's dw), the
        dense blocks reused (only their diagonals change)."""
        structure, hess_nz, jac_nz, diag, delta_c = self._args
        if not self._dense:
            return _Factor(structure, hess_nz, jac_nz, diag + delta, delta_c)
        eye = delta * np.eye(self.nw)
        return _Factor(structure, hess_nz, jac_nz, diag + delta, delta_c,
                       (self._w + eye, self._j, self._d, self._schur + eye))

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        if not self._dense:
            return self._splu.solve(rhs)
        sol = self._schur_solve(rhs)
        scale = REFINE_TOL * max(np.abs(rhs).max(initial=0.0), 1e-300)
        for _ in range(REFINEMENTS):
            residual = rhs - self._times(sol)
            if np.abs(residual).max(initial=0.0) <= scale:
                break
            sol = sol + self._schur_solve(residual)
        return sol

    def _schur_solve(self, rhs):
        r_w, r_c = rhs[:self.nw], rhs[self.nw:]
        x_w, _ = lapack.dpotrs(self._c, r_w + self._j.T @ (r_c / self._d), lower=1)
        return np.concatenate([x_w, (self._j @ x_w - r_c) / self._d])

    def _times(self, x):
        x_w, x_c = x[:self.nw], x[self.nw:]
        return np.concatenate([self._w @ x_w + self._j.T @ x_c, self._j @ x_w - self._d * x_c])


@lru_cache(maxsize=1)
def _blas() -> ThreadpoolController:
    """The process's BLAS libraries (found once: about 15 ms), whose threads a solve limits."""
    return ThreadpoolController()
