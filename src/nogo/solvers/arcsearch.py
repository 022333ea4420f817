"""A primal-dual interior-point method whose step follows an arc of an ellipse (``arcsearch``), or the Newton
line (``linesearch``, the baseline that isolates what the arc buys): the same code otherwise.

The derivation: the docs site, `derivations/arc-search.md`."""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack
from scipy.sparse.linalg import splu
from threadpoolctl import ThreadpoolController

from nogo.solvers.base import (
    CONVERGED,
    JACOBIAN_REGULARIZATION,
    JACOBIAN_REGULARIZATION_POWER,
    NLPResult,
    SolverOptions,
)

KAPPA_EPS, TAU_MIN = 10.0, 0.99
"""Barrier problem solved at E_mu <= KAPPA_EPS mu (IPOPT's barrier_tol_factor); the least fraction to the
boundary (tau_min)."""
MU_COLD, MU_WARM, MU_WARM_MULTIPLIERS = 0.1, 1e-5, 1e-7
"""First barrier parameter from a cold start, a good guess, and a solution's multipliers."""
PUSH, PUSH_WARM_MULTIPLIERS = 1e-2, 1e-9
"""How far the start is pushed inside its bounds (IPOPT's bound_push / bound_frac), and from a solution with
its multipliers (which keeps its point; a good guess without multipliers is pushed like a cold start, since
the exact path touches the zones that the nodes must clear by a margin)."""
REFINEMENTS, REFINE_TOL = 2, 1e-12
"""Iterative refinements of a Schur-complement solve at most, and the residual (relative to the right-hand
side's largest entry) that ends them."""
SCHUR_MAX = 1500
"""Most primal unknowns (variables and slacks) for the dense Schur complement with its exact inertia test;
more: SuperLU and the curvature test (see :class:`_Factor`)."""
BLAS_THREADS = 1
"""BLAS threads during a solve: the KKT matrices are a few hundred rows, where OpenBLAS's threads buy little,
and where other processes share the cores they cost much (a 392 x 392 symmetric indefinite factorisation,
``dsytrf``: 21 ms with OpenBLAS's 2 threads, 7.9 ms with 1, measured while two other processes ran)."""
DELTA_FIRST, DELTA_MIN, DELTA_DECREASE, DELTA_GROW, DELTA_GROW_FIRST, DELTA_MAX = \
    1e-4, 1e-20, 1 / 3, 8.0, 100.0, 1e40
"""Hessian regularisation (IPOPT's first_hessian_perturbation, min, dec_fact, inc_fact, first_inc_fact, max)."""
MU_MAX_FACTOR, MONOTONE_FACTOR, FREE_MEMORY, KAPPA_FREE = 1e3, 0.8, 4, 0.9999
"""The free mode (IPOPT's adaptive barrier): mu at most MU_MAX_FACTOR times the first average
complementarity (mu_max_fact); on leaving it, the monotone mode starts from MONOTONE_FACTOR times the average
(adaptive_mu_monotone_init_factor); a step must lower the optimality error below KAPPA_FREE times the largest
of the last FREE_MEMORY accepted (adaptive_mu_kkterror_red_iters, _fact)."""
KAPPA_CURVATURE = 1e-10
"""Curvature test (SuperLU path): d_w^T (H + Sigma + dw I) d_w >= KAPPA_CURVATURE |d_w|^2."""
GAMMA_THETA, GAMMA_PHI, DELTA_SWITCH, S_THETA, S_PHI, ETA_PHI = 1e-5, 1e-5, 1.0, 1.1, 2.3, 1e-4
"""Filter line search (IPOPT's gamma_theta, gamma_phi, delta, s_theta, s_phi, eta_phi)."""
BACKTRACKS, SOC_MAX, KAPPA_SOC = 40, 4, 0.99
"""Most halvings of a line step, second-order corrections and their required decrease."""
ARC_RATIO = 1.0
"""The arc is tried only where its second-order term is at most this times the first (|e_w| <= |d_w|):
beyond, the Taylor model it follows is not to be trusted."""
RESTORATION_ITERATIONS, RESTORATION_DECREASE = 100, 0.9
"""Most restoration steps, and the reduction of theta that ends a restoration."""
KAPPA_SIGMA = 1e10
"""Bound multipliers stay within [mu / (KAPPA_SIGMA distance), KAPPA_SIGMA mu / distance]."""
ACCEPTABLE_FACTOR, ACCEPTABLE_ITERATIONS = 1e3, 15
"""The acceptable level (ACCEPTABLE_FACTOR tol) and the iterations in a row at it that end a solve."""
SCALE_MAX = 100.0
"""Multiplier size above which stationarity and complementarity are scaled (IPOPT's s_max)."""
MULTIPLIER_INIT_MAX = 1e3
"""Least-squares first multipliers larger than this are dropped (IPOPT's constr_mult_init_max)."""
EPS = np.finfo(float).eps


class _Buffered:
    """A CasADi function of dense vectors evaluated through its buffer (``Function.buffer``): no conversion
    to and from CasADi's matrices, which cost 0.8 ms a call on the PS problem against 0.03 ms for the
    evaluation itself. Returns a fresh copy of the single output; one evaluation at a time (the buffer is the
    object's own)."""

    def __init__(self, fn: ca.Function):
        self._fn = fn
        self._args = [np.zeros(fn.size1_in(i) * fn.size2_in(i)) for i in range(fn.n_in())]
        self._out = np.zeros(fn.size1_out(0) * fn.size2_out(0))
        self._eval = None
        if hasattr(fn, "buffer"):  # CasADi's low-overhead interface; else the ordinary call
            self._buffer, self._eval = fn.buffer()
            for i, arg in enumerate(self._args):
                self._buffer.set_arg(i, memoryview(arg))
            self._buffer.set_res(0, memoryview(self._out))

    def __call__(self, *args) -> np.ndarray:
        if self._eval is None:
            return self._fn(*args).full().ravel()
        for slot, value in zip(self._args, args, strict=False):
            slot[:] = np.asarray(value, dtype=float).ravel()
        self._eval()
        return self._out.copy()


class _Derivatives:
    """CasADi functions of one NLP: values, first and second derivatives, and the second directional
    derivatives along a direction that the second-order system needs."""

    def __init__(self, nlp: dict):
        x, p, f, g = nlp["x"], nlp.get("p", ca.SX.sym("p", 0)), nlp["f"], nlp.get("g", ca.SX(0, 1))
        nx, ng = x.numel(), g.numel()
        lam = ca.SX.sym("lam", ng)
        grad_f = ca.gradient(f, x)
        jac = ca.jacobian(g, x)
        hess = ca.hessian(f + ca.dot(lam, g), x)[0]
        self.nx, self.ng = nx, ng
        self.jac_rows, self.jac_cols = (np.asarray(v, dtype=np.int64) for v in jac.sparsity().get_triplet())
        self.hess_rows, self.hess_cols = (np.asarray(v, dtype=np.int64) for v in hess.sparsity().get_triplet())
        self.values = _Buffered(ca.Function("values", [x, p], [ca.vertcat(f, g)]))
        self.first = _Buffered(ca.Function("first", [x, p, lam], [ca.vertcat(
            f, grad_f, g, ca.vertcat(*jac.nonzeros()), ca.vertcat(*hess.nonzeros()))]))
        # d^2/dt^2 of grad L(x + t dx, lam + t dlam) and of g(x + t dx), at t = 0
        t, dx, dlam = ca.SX.sym("t"), ca.SX.sym("dx", nx), ca.SX.sym("dlam", ng)
        grad_lag = ca.Function("grad_lag", [x, p, lam], [grad_f + ca.mtimes(jac.T, lam)])
        moved = grad_lag(x + t * dx, p, lam + t * dlam)
        g_moved = ca.substitute(g, x, x + t * dx)
        d2_lag = ca.substitute(ca.jacobian(ca.jacobian(moved, t), t), t, 0)
        d2_g = ca.substitute(ca.jacobian(ca.jacobian(g_moved, t), t), t, 0)
        self.second = _Buffered(ca.Function("second", [x, p, lam, dx, dlam], [ca.vertcat(d2_lag, d2_g)]))

    def evaluate(self, x, p, lam):
        """f, grad f, g, the Jacobian's and the Lagrangian Hessian's nonzeros."""
        out = self.first(x, p, lam)
        nx, ng, nj = self.nx, self.ng, len(self.jac_rows)
        return out[0], out[1:1 + nx], out[1 + nx:1 + nx + ng], out[1 + nx + ng:1 + nx + ng + nj], \
            out[1 + nx + ng + nj:]

    def value(self, x, p):
        """f and g."""
        out = self.values(x, p)
        return out[0], out[1:]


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


@dataclass
class _Problem:
    """One solve's bounds: the free variables, equality and inequality rows, and w's finite bounds."""

    free: np.ndarray
    fixed: np.ndarray
    eq: np.ndarray
    ineq: np.ndarray
    low: np.ndarray
    up: np.ndarray
    lbg: np.ndarray

    def __post_init__(self):
        self.has_l, self.has_u = np.isfinite(self.low), np.isfinite(self.up)
        self.L, self.U = np.flatnonzero(self.has_l), np.flatnonzero(self.has_u)
        self.n_free = self.free.size
        self.nw = self.low.size
        self.n_pairs = self.L.size + self.U.size

    def gaps(self, w):
        """Distances to the lower and upper bounds (1 where there is none)."""
        return np.where(self.has_l, w - self.low, 1.0), np.where(self.has_u, self.up - w, 1.0)

    def residual(self, g, w):
        """c(w): g - b on equality rows, g - s on the others."""
        c = g - np.where(self.eq, self.lbg, 0.0)
        c[self.ineq] -= w[self.n_free:]
        return c

    def sigma(self, z_l, z_u, gap_l, gap_u) -> np.ndarray:
        """The barrier terms' diagonal Sigma = z_l / (w - l) + z_u / (u - w)."""
        out = np.zeros(self.nw)
        out[self.L] += z_l[self.L] / gap_l[self.L]
        out[self.U] += z_u[self.U] / gap_u[self.U]
        return out

    def inside(self, w) -> bool:
        return not (np.any(w[self.L] <= self.low[self.L]) or np.any(w[self.U] >= self.up[self.U]))

    def barrier(self, f, w, mu) -> float:
        phi = f
        if self.L.size:
            phi -= mu * np.log(w[self.L] - self.low[self.L]).sum()
        if self.U.size:
            phi -= mu * np.log(self.up[self.U] - w[self.U]).sum()
        return phi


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
            return _Solve(self, prob, kkt, x, p, lam_x0, lam_g0, opt).run()


@lru_cache(maxsize=1)
def _blas() -> ThreadpoolController:
    """The process's BLAS libraries (found once: about 15 ms), whose threads a solve limits."""
    return ThreadpoolController()


class _Solve:
    """The state of one solve (the iterate, the barrier parameter, the filter) and its steps."""

    def __init__(self, solver: ArcSearchSolver, prob: _Problem, kkt: _KKTStructure, x, p, lam_x0, lam_g0,
                 options: SolverOptions):
        self.d, self.opt, self.arc = solver.d, options, solver.arc
        self.prob, self.kkt, self.x, self.p = prob, kkt, x, p
        self.lam_x0, self.lam_g0 = lam_x0, lam_g0
        self.t_start = time.perf_counter()
        self.iterations = 0
        self.delta_w_last = 0.0
        self.filter: list[tuple[float, float]] = []
        self.cache = None
        """(w, y, derivatives) at the point the free mode last took, evaluated by its acceptance test."""

    # ---- helpers ----------------------------------------------------------------------------------------
    def full_x(self, w):
        out = self.x.copy()
        out[self.prob.free] = w[:self.prob.n_free]
        return out

    def measures(self, w, mu):
        """(theta, phi, f, g) at a trial point; infinite outside the bounds or where a function is not finite."""
        if not self.prob.inside(w):
            return math.inf, math.inf, math.nan, None
        f, g = self.d.value(self.full_x(w), self.p)
        if not (np.isfinite(f) and np.all(np.isfinite(g))):
            return math.inf, math.inf, math.nan, None
        return float(np.abs(self.prob.residual(g, w)).sum()), self.prob.barrier(f, w, mu), f, g

    def acceptable_to_filter(self, theta, phi) -> bool:
        return all(theta < th or phi < ph for th, ph in self.filter)

    def clip_multipliers(self, w, z_l, z_u, mu):
        pr = self.prob
        gap_l, gap_u = pr.gaps(w)
        L, U = pr.L, pr.U
        z_l = np.where(pr.has_l, z_l, 0.0)
        z_u = np.where(pr.has_u, z_u, 0.0)
        z_l[L] = np.clip(z_l[L], mu / (KAPPA_SIGMA * gap_l[L]), KAPPA_SIGMA * mu / gap_l[L])
        z_u[U] = np.clip(z_u[U], mu / (KAPPA_SIGMA * gap_u[U]), KAPPA_SIGMA * mu / gap_u[U])
        return z_l, z_u

    def least_squares_multipliers(self, w, z_l, z_u):
        """IPOPT's first multipliers: y minimising |grad f + J_c^T y - z_l + z_u| (from the system
        [[I, J_c^T], [J_c, 0]] [d; y] = [-(grad f - z_l + z_u); 0]); zero when that is larger than
        MULTIPLIER_INIT_MAX or the system is singular."""
        pr, kkt, d = self.prob, self.kkt, self.d
        _, grad_f, _, jac_nz, _ = d.evaluate(self.full_x(w), self.p, np.zeros(d.ng))
        rhs = np.concatenate([-(np.concatenate([grad_f[pr.free], np.zeros(pr.ineq.size)]) - z_l + z_u),
                              np.zeros(d.ng)])
        factor = kkt.factor(np.zeros(d.hess_rows.size), jac_nz, np.ones(pr.nw), JACOBIAN_REGULARIZATION)
        if not factor.ok:
            return np.zeros(d.ng)
        y = factor.solve(rhs)[pr.nw:]
        if not np.all(np.isfinite(y)) or np.abs(y).max(initial=0.0) > MULTIPLIER_INIT_MAX:
            return np.zeros(d.ng)
        return y

    def result(self, w, y, z_l, z_u, status) -> NLPResult:
        pr, d = self.prob, self.d
        xf = self.full_x(w)
        lam_x = np.zeros(d.nx)
        lam_x[pr.free] = (z_u - z_l)[:pr.n_free]
        if np.any(pr.fixed):  # the multiplier of a fixed variable closes stationarity
            _, grad_f, _, jac_nz, _ = d.evaluate(xf, self.p, y)
            jac = sp.csr_matrix((jac_nz, (d.jac_rows, d.jac_cols)), shape=(d.ng, d.nx))
            lam_x[pr.fixed] = -(grad_f + jac.T @ y)[pr.fixed]
        f_final, _ = d.value(xf, self.p)
        return NLPResult(xf, lam_x, y.copy(), float(f_final), status, self.iterations, status in CONVERGED)

    # ---- the direction --------------------------------------------------------------------------------------
    def factorise(self, hess_nz, jac_nz, sigma, mu, rhs):
        """The regularised factorisation (IPOPT's inertia correction) and the solution of ``rhs``; None when
        no regularisation gives the right inertia."""
        kkt, pr = self.kkt, self.prob
        delta_w, delta_c = 0.0, JACOBIAN_REGULARIZATION * mu ** JACOBIAN_REGULARIZATION_POWER
        base = kkt.factor(hess_nz, jac_nz, sigma, delta_c)
        while True:
            factor = base if delta_w == 0.0 else base.shifted(delta_w)
            sol = None
            if factor.inertia_ok is not None:
                good = factor.inertia_ok
                if good:
                    sol = factor.solve(rhs)
            else:
                sol = factor.solve(rhs) if factor.ok else None
                good = sol is not None and np.all(np.isfinite(sol)) and \
                    kkt.curvature(hess_nz, sol[:pr.nw]) + sol[:pr.nw] @ ((sigma + delta_w) * sol[:pr.nw]) \
                    >= KAPPA_CURVATURE * (sol[:pr.nw] @ sol[:pr.nw])
            if good and np.all(np.isfinite(sol)):
                if delta_w > 0:
                    self.delta_w_last = delta_w
                return factor, sol
            if delta_w == 0.0:
                delta_w = DELTA_FIRST if self.delta_w_last == 0.0 else max(DELTA_MIN,
                                                                           DELTA_DECREASE * self.delta_w_last)
            else:
                delta_w *= DELTA_GROW_FIRST if self.delta_w_last == 0.0 else DELTA_GROW
            if delta_w > DELTA_MAX:
                return None, None

    # ---- the solve ------------------------------------------------------------------------------------------
    def run(self) -> NLPResult:
        pr, d, opt, kkt = self.prob, self.d, self.opt, self.kkt
        L, U = pr.L, pr.U
        f0, g0 = d.value(self.x, self.p)
        if not (np.all(np.isfinite(g0)) and np.isfinite(f0)):
            return NLPResult(self.x, None, None, math.nan, "Evaluation_Error", 0, False)
        if np.any(np.abs(g0 - pr.lbg)[kkt.constant_rows] > opt.tol):  # an equality the fixed variables break
            return NLPResult(self.x, None, None, float(f0), "Infeasible_Problem_Detected", 0, False)
        mu = MU_WARM_MULTIPLIERS if opt.warm_multipliers else (MU_WARM if opt.warm else MU_COLD)
        w = _push_inside(np.concatenate([self.x[pr.free], g0[pr.ineq]]), pr.low, pr.up,
                         PUSH_WARM_MULTIPLIERS if opt.warm_multipliers else PUSH)
        y = np.zeros(d.ng) if self.lam_g0 is None else np.asarray(self.lam_g0, float).ravel()[:d.ng].copy()
        given = np.concatenate([np.zeros(pr.n_free) if self.lam_x0 is None
                                else np.asarray(self.lam_x0, float).ravel()[pr.free], y[pr.ineq]])
        gap_l, gap_u = pr.gaps(w)
        z_l, z_u = np.zeros(pr.nw), np.zeros(pr.nw)
        if opt.warm_multipliers:  # on the central path of mu, or the multipliers given where larger
            z_l[L] = np.maximum(-given[L], mu / gap_l[L])
            z_u[U] = np.maximum(given[U], mu / gap_u[U])
        else:
            z_l[L], z_u[U] = 1.0, 1.0
        if self.lam_g0 is None:
            y = self.least_squares_multipliers(w, z_l, z_u)
        mu_min = opt.tol / 10
        acceptable_run, small_steps = 0, 0
        theta_max = theta_min = None

        warm = opt.warm or opt.warm_multipliers
        free = True  # IPOPT's adaptive strategy, from a good guess too (its first mu small)
        refs: list[float] = []
        mu_max = None

        while True:
            xf = self.full_x(w)
            cached = self.cache
            if cached is not None and cached[0] is w and cached[1] is y:
                f, grad_f, g, jac_nz, hess_nz = cached[2]  # evaluated at the trial point the free mode took
            else:
                f, grad_f, g, jac_nz, hess_nz = d.evaluate(xf, self.p, y)
            self.cache = None
            if not (np.isfinite(f) and np.all(np.isfinite(grad_f)) and np.all(np.isfinite(g))
                    and np.all(np.isfinite(jac_nz)) and np.all(np.isfinite(hess_nz))):
                return self.result(w, y, z_l, z_u, "Evaluation_Error")
            grad_w, stationarity, c = self.residuals(w, y, z_l, z_u, grad_f, g, jac_nz)
            gap_l, gap_u = pr.gaps(w)

            def error(mu_):
                return self.optimality_error(stationarity, c, y, z_l, z_u, gap_l, gap_u, mu_)

            # ---- convergence ------------------------------------------------------------------------------
            e0 = error(0.0)
            if e0 <= opt.tol:
                return self.result(w, y, z_l, z_u, "Solve_Succeeded")
            acceptable_run = acceptable_run + 1 if e0 <= ACCEPTABLE_FACTOR * opt.tol else 0
            if acceptable_run >= ACCEPTABLE_ITERATIONS:
                return self.result(w, y, z_l, z_u, "Solved_To_Acceptable_Level")
            if self.iterations >= opt.max_iter:
                return self.result(w, y, z_l, z_u, "Maximum_Iterations_Exceeded")
            if time.perf_counter() - self.t_start > opt.max_seconds:
                return self.result(w, y, z_l, z_u, "Maximum_WallTime_Exceeded")
            self.iterations += 1

            # ---- 1. the barrier parameter (monotone mode) --------------------------------------------------
            if not free:
                if mu > mu_min and error(mu) <= KAPPA_EPS * mu:  # the barrier problem is solved: back to the
                    free, refs = True, []                          # free mode

            # ---- 2. the Newton direction --------------------------------------------------------------------
            sigma = pr.sigma(z_l, z_u, gap_l, gap_u)

            def condensed(r1, r2, r3, r4):
                """Right side of the condensed system for F'(v) dv = (r1, r2, r3, r4)."""
                top = r1.copy()
                top[L] += r3[L] / gap_l[L]
                top[U] -= r4[U] / gap_u[U]
                return np.concatenate([top, r2])

            def expand(sol, r3, r4):
                dw, dy = sol[:pr.nw], sol[pr.nw:]
                dz_l, dz_u = np.zeros(pr.nw), np.zeros(pr.nw)
                dz_l[L] = (r3[L] - z_l[L] * dw[L]) / gap_l[L]
                dz_u[U] = (r4[U] + z_u[U] * dw[U]) / gap_u[U]
                return dw, dy, dz_l, dz_u

            def targets(mu_):
                return np.where(pr.has_l, mu_ - gap_l * z_l, 0.0), np.where(pr.has_u, mu_ - gap_u * z_u, 0.0)

            r3, r4 = targets(0.0 if free else mu)  # the free mode probes with the affine-scaling direction
            factor, sol = self.factorise(hess_nz, jac_nz, sigma, mu, condensed(-stationarity, -c, r3, r4))
            if factor is None:
                return self.result(w, y, z_l, z_u, "Regularization_Failure")
            average = ((gap_l * z_l)[L].sum() + (gap_u * z_u)[U].sum()) / max(pr.n_pairs, 1)
            if free:
                if mu_max is None:  # from a good guess, never above its first mu (which keeps it where it is)
                    mu_max = mu if warm else MU_MAX_FACTOR * max(average, mu_min)
                mu = self.probe(expand(sol, r3, r4), gap_l, gap_u, z_l, z_u, average, mu_min, mu_max)
                r3, r4 = targets(mu)
                sol = factor.solve(condensed(-stationarity, -c, r3, r4))

            def directions(mu_, r3, r4, sol):
                """The Newton direction d for mu_, the second-order terms of the arcs (arcsearch, where the
                second derivative e is small enough to trust: e for the ellipse that follows the central
                path's curvature, e / 2 for the one that ends at its Taylor point), and the context of a step
                search."""
                newton = expand(sol, r3, r4)
                dw = newton[0]
                grad_phi = grad_w.copy()
                grad_phi[L] -= mu_ / gap_l[L]
                grad_phi[U] += mu_ / gap_u[U]
                ctx = _StepContext(w, y, z_l, z_u, gap_l, gap_u, theta0, pr.barrier(f, w, mu_),
                                   float(grad_phi @ dw), mu_, max(TAU_MIN, 1.0 - mu_), theta_max, theta_min)
                # ---- 3. the second derivative (arc only) ----------------------------------------------------
                if not self.arc:
                    return newton, (), ctx
                dx_full = np.zeros(d.nx)
                dx_full[pr.free] = dw[:pr.n_free]
                second = d.second(xf, self.p, y, dx_full, newton[1])
                q3 = np.where(pr.has_l, -2 * dw * newton[2], 0.0)
                q4 = np.where(pr.has_u, 2 * dw * newton[3], 0.0)
                r1 = -np.concatenate([second[:d.nx][pr.free], np.zeros(pr.ineq.size)])
                sol2 = factor.solve(condensed(r1, -second[d.nx:], q3, q4))
                if not (np.all(np.isfinite(sol2)) and np.linalg.norm(sol2[:pr.nw]) <= ARC_RATIO * np.linalg.norm(dw)):
                    return newton, (), ctx
                e = expand(sol2, q3, q4)
                return newton, (e, tuple(0.5 * part for part in e)), ctx

            theta0 = float(np.abs(c).sum())
            if theta_max is None:
                theta_max, theta_min = 1e4 * max(1.0, theta0), 1e-4 * max(1.0, theta0)
            newton, arcs, ctx = directions(mu, r3, r4, sol)

            # ---- 4. the step ----------------------------------------------------------------------------------
            step = None
            if free:  # the full step (arcsearch: the best of the line's and the arcs' end points), if it
                # lowers the optimality error against the last FREE_MEMORY accepted ones; else monotone mode
                refs = ([*refs, e0])[-FREE_MEMORY:]
                step = self.free_step(ctx, newton, arcs, max(refs))
                if step is None:
                    free, self.filter = False, []
                    mu = max(mu_min, MONOTONE_FACTOR * average)
                    r3, r4 = targets(mu)
                    sol = factor.solve(condensed(-stationarity, -c, r3, r4))
                    newton, arcs, ctx = directions(mu, r3, r4, sol)
            if step is None:  # monotone mode: the arcs' end points (arcsearch) against the line search's point
                step = self.search_line(ctx, newton, factor, condensed, expand, stationarity, c, r3, r4)
                for curve in arcs:
                    arc = self.search_arc(ctx, newton, curve)
                    if arc is not None and (step is None or _better(arc, step, max(1.0, np.abs(y).max(initial=0.0)))):
                        step = arc
            if step is None:  # no step passes: restoration
                restored = self.restoration(w, z_l, z_u, mu, theta0, ctx.phi0)
                if isinstance(restored, str):
                    return self.result(w, y, z_l, z_u, restored)
                w_new, z_l, z_u = restored
                y = self.least_squares_multipliers(w_new, z_l, z_u)
            else:
                self.take(ctx, step.kind)
                w_new, y, z_l, z_u = step.w, step.y, step.z_l, step.z_u
            if np.abs(w_new - w).max(initial=0.0) <= 10 * EPS * max(1.0, np.abs(w).max(initial=0.0)):
                small_steps += 1
                if small_steps >= 3:
                    return self.result(w_new, y, z_l, z_u, "Search_Direction_Becomes_Too_Small")
            else:
                small_steps = 0
            w = w_new
            z_l, z_u = self.clip_multipliers(w, z_l, z_u, mu)

    # ---- step searches --------------------------------------------------------------------------------------
    def accept(self, ctx, theta, phi, model, fraction) -> str | None:
        """IPOPT's acceptance of a trial point: 'f' (Armijo under the switching rule), 'h' (filter sufficient
        decrease; the filter grows), or None."""
        if theta > ctx.theta_max or not self.acceptable_to_filter(theta, phi):
            return None
        switching = ctx.slope < 0 and model < 0 and ctx.theta0 <= ctx.theta_min and \
            (-model) ** S_PHI * fraction ** (1 - S_PHI) > DELTA_SWITCH * ctx.theta0 ** S_THETA
        slack = 10 * EPS * abs(ctx.phi0)
        if switching:
            return "f" if phi <= ctx.phi0 + ETA_PHI * model + slack else None
        if theta <= (1 - GAMMA_THETA) * ctx.theta0 or phi <= ctx.phi0 - GAMMA_PHI * ctx.theta0 + slack:
            return "h"
        return None

    def take(self, ctx, kind):
        if kind == "h":  # the filter keeps the point we leave
            self.filter.append(((1 - GAMMA_THETA) * ctx.theta0, ctx.phi0 - GAMMA_PHI * ctx.theta0))

    def arc_point(self, ctx, v1, v2) -> tuple:
        """The end point (w, y, z_l, z_u) of the ellipse v + v1 sin a + v2 (1 - cos a) at the largest a the
        fraction to the boundary allows (primal and dual separately)."""
        pr = self.prob
        L, U = pr.L, pr.U
        dw, dy, dzl, dzu = v1
        ew, ey, ezl, ezu = v2
        a = min(_arc_ratio(ctx.gap_l[L], -dw[L], ew[L], ctx.tau), _arc_ratio(ctx.gap_u[U], dw[U], -ew[U], ctx.tau))
        a_d = min(_arc_ratio(ctx.z_l[L], -dzl[L], ezl[L], ctx.tau), _arc_ratio(ctx.z_u[U], -dzu[U], ezu[U], ctx.tau))
        s, k = math.sin(a), 1 - math.cos(a)
        sd, kd = math.sin(a_d), 1 - math.cos(a_d)
        return (ctx.w + s * dw + k * ew, ctx.y + s * dy + k * ey, ctx.z_l + sd * dzl + kd * ezl,
                ctx.z_u + sd * dzu + kd * ezu, s)

    def line_point(self, ctx, v1) -> tuple:
        """The Newton step's point (w, y, z_l, z_u) at the largest step the fraction to the boundary allows."""
        pr = self.prob
        L, U = pr.L, pr.U
        dw, dy, dzl, dzu = v1
        t = _line_max(ctx.gap_l, -dw, L, ctx.tau, ctx.gap_u, U)
        t_d = min(_ratio(ctx.z_l[L], -dzl[L], ctx.tau), _ratio(ctx.z_u[U], -dzu[U], ctx.tau))
        return ctx.w + t * dw, ctx.y + t * dy, ctx.z_l + t_d * dzl, ctx.z_u + t_d * dzu, t

    def search_arc(self, ctx, v1, v2) -> _Trial | None:
        """The arc's end point (:meth:`arc_point`), if the filter accepts it (no backtracking on the arc: a
        shorter arc is a shorter Newton step plus a smaller correction, which the line search already
        covers)."""
        w_try, y_try, z_l, z_u, s = self.arc_point(ctx, v1, v2)
        theta, phi, _, _ = self.measures(w_try, ctx.mu)
        kind = self.accept(ctx, theta, phi, s * ctx.slope, s)
        return _Trial(w_try, y_try, z_l, z_u, theta, phi, kind) if kind else None

    def free_step(self, ctx, newton, arcs, reference: float) -> _Trial | None:
        """The free mode's step: the full step on the line, and (arcsearch) the end points of the arcs, judged
        by the optimality error of the barrier-free conditions there; the best one if its error is below
        KAPPA_FREE times ``reference`` (the largest of the last FREE_MEMORY accepted), else None. Its
        derivatives are kept for the next iteration."""
        best, best_eval = None, None
        for point in [self.line_point(ctx, newton)] + [self.arc_point(ctx, newton, curve) for curve in arcs]:
            w_try, y_try, z_l, z_u, _ = point
            if not self.prob.inside(w_try):
                continue
            z_l, z_u = self.clip_multipliers(w_try, z_l, z_u, ctx.mu)
            values = self.d.evaluate(self.full_x(w_try), self.p, y_try)
            f, grad_f, g, jac_nz, _ = values
            if not (np.isfinite(f) and np.all(np.isfinite(g)) and np.all(np.isfinite(grad_f))
                    and np.all(np.isfinite(jac_nz))):
                continue
            pr = self.prob
            _, stationarity, c = self.residuals(w_try, y_try, z_l, z_u, grad_f, g, jac_nz)
            theta = float(np.abs(c).sum())
            if theta > ctx.theta_max:
                continue
            gap_l, gap_u = pr.gaps(w_try)
            err = self.optimality_error(stationarity, c, y_try, z_l, z_u, gap_l, gap_u, 0.0)
            if best is None or err < best.error:
                best = _Trial(w_try, y_try, z_l, z_u, theta, pr.barrier(f, w_try, ctx.mu), "free", err)
                best_eval = values
        if best is None or not best.error <= KAPPA_FREE * reference:
            return None
        self.cache = (best.w, best.y, best_eval)
        return best

    def residuals(self, w, y, z_l, z_u, grad_f, g, jac_nz) -> tuple:
        """grad_w f, the stationarity residual grad f + J_c^T y - z_l + z_u, and c(w), from the derivatives
        at w."""
        pr = self.prob
        grad_w = np.concatenate([grad_f[pr.free], np.zeros(pr.ineq.size)])
        jt_y = self.kkt.jacobian_transpose_times(jac_nz, y)
        return grad_w, grad_w + np.concatenate([jt_y, -y[pr.ineq]]) - z_l + z_u, pr.residual(g, w)

    def optimality_error(self, stationarity, c, y, z_l, z_u, gap_l, gap_u, mu) -> float:
        """IPOPT's scaled optimality error of the barrier problem of ``mu`` (0: of the problem itself):
        stationarity and complementarity divided by the average multiplier where that exceeds SCALE_MAX."""
        pr = self.prob
        z_sum = z_l.sum() + z_u.sum()
        s_d = max(SCALE_MAX, (np.abs(y).sum() + z_sum) / max(self.d.ng + pr.n_pairs, 1)) / SCALE_MAX
        s_c = max(SCALE_MAX, z_sum / max(pr.n_pairs, 1)) / SCALE_MAX
        comp = max(np.abs((gap_l * z_l)[pr.L] - mu).max(initial=0.0),
                   np.abs((gap_u * z_u)[pr.U] - mu).max(initial=0.0)) / s_c
        return max(np.abs(stationarity).max(initial=0.0) / s_d, np.abs(c).max(initial=0.0), comp)

    def probe(self, affine, gap_l, gap_u, z_l, z_u, average, mu_min, mu_max) -> float:
        """Mehrotra's probing (IPOPT's ``mu_oracle=probing``): mu = sigma times the average complementarity,
        sigma = (average after the longest affine-scaling step to the boundary / average now)^3."""
        pr = self.prob
        L, U = pr.L, pr.U
        if pr.n_pairs == 0:
            return mu_min
        dw, _, dzl, dzu = affine
        t = _line_max(gap_l, -dw, L, 1.0, gap_u, U)
        t_d = min(_ratio(z_l[L], -dzl[L], 1.0), _ratio(z_u[U], -dzu[U], 1.0))
        after = ((gap_l[L] + t * dw[L]) @ (z_l[L] + t_d * dzl[L]) +
                 (gap_u[U] - t * dw[U]) @ (z_u[U] + t_d * dzu[U])) / pr.n_pairs
        sigma = min(1.0, max(after, 0.0) / max(average, EPS)) ** 3
        return min(mu_max, max(mu_min, sigma * average))

    def search_line(self, ctx, v1, factor, condensed, expand, stationarity, c, r3, r4) -> _Trial | None:
        """IPOPT's backtracking line search on the Newton direction, with second-order corrections after a
        rejected full step; None if no step passes."""
        pr = self.prob
        L, U = pr.L, pr.U
        dw, dy, dzl, dzu = v1
        t_max = _line_max(ctx.gap_l, -dw, L, ctx.tau, ctx.gap_u, U)
        t_d = min(_ratio(ctx.z_l[L], -dzl[L], ctx.tau), _ratio(ctx.z_u[U], -dzu[U], ctx.tau))

        def done(w_try, y_try, kind, theta, phi):
            return _Trial(w_try, y_try, ctx.z_l + t_d * dzl, ctx.z_u + t_d * dzu, theta, phi, kind)

        t = t_max
        for trial in range(BACKTRACKS):
            w_try = ctx.w + t * dw
            theta, phi, _, g_try = self.measures(w_try, ctx.mu)
            kind = self.accept(ctx, theta, phi, t * ctx.slope, t)
            if kind:
                return done(w_try, ctx.y + t * dy, kind, theta, phi)
            if trial == 0 and g_try is not None and theta >= ctx.theta0:  # second-order corrections
                c_soc = t * c + pr.residual(g_try, w_try)
                theta_prev = theta
                for _ in range(SOC_MAX):
                    sol = factor.solve(condensed(-stationarity, -c_soc, r3, r4))
                    ws, ys = sol[:pr.nw], sol[pr.nw:]
                    t_soc = _line_max(ctx.gap_l, -ws, L, ctx.tau, ctx.gap_u, U)
                    w_soc = ctx.w + t_soc * ws
                    theta_s, phi_s, _, g_soc = self.measures(w_soc, ctx.mu)
                    kind = self.accept(ctx, theta_s, phi_s, t * ctx.slope, t)
                    if kind:
                        return done(w_soc, ctx.y + t_soc * ys, kind, theta_s, phi_s)
                    if g_soc is None or theta_s > KAPPA_SOC * theta_prev:
                        break
                    theta_prev = theta_s
                    c_soc = t_soc * c_soc + pr.residual(g_soc, w_soc)
            t /= 2
            if t * np.abs(dw).max(initial=0.0) <= 10 * EPS * max(1.0, np.abs(ctx.w).max(initial=0.0)):
                break
        return None

    def restoration(self, w, z_l, z_u, mu, theta_start, phi_start):
        """Levenberg-Marquardt steps on |c|^2 / 2 inside the bounds, until a point acceptable to the filter
        (with the point we leave added) reduces theta by RESTORATION_DECREASE; the new (w, z_l, z_u), or the
        status that ends the solve."""
        pr, d, kkt = self.prob, self.d, self.kkt
        self.filter.append(((1 - GAMMA_THETA) * theta_start, phi_start - GAMMA_PHI * theta_start))
        rho = 1e-4
        theta = theta_start
        zero_hess = np.zeros(d.hess_rows.size)
        tau = max(TAU_MIN, 1.0 - mu)
        for _ in range(RESTORATION_ITERATIONS):
            if self.iterations >= self.opt.max_iter:
                return "Maximum_Iterations_Exceeded"
            if time.perf_counter() - self.t_start > self.opt.max_seconds:
                return "Maximum_WallTime_Exceeded"
            self.iterations += 1
            _, _, g, jac_nz, _ = d.evaluate(self.full_x(w), self.p, np.zeros(d.ng))
            c = pr.residual(g, w)
            gap_l, gap_u = pr.gaps(w)
            sigma = pr.sigma(z_l, z_u, gap_l, gap_u)
            grad = -np.concatenate([kkt.jacobian_transpose_times(jac_nz, c), -c[pr.ineq]])
            improved = False
            while rho < 1e20:
                factor = kkt.factor(zero_hess, jac_nz, rho * (1.0 + sigma), 1.0)
                if not factor.ok:
                    rho *= 10
                    continue
                step = factor.solve(np.concatenate([np.zeros(pr.nw), -c]))[:pr.nw]
                t = _line_max(gap_l, -step, pr.L, tau, gap_u, pr.U)
                w_try = w + t * step
                theta_try, phi_try, _, _ = self.measures(w_try, mu)
                if theta_try < (1 - 1e-4 * t) * theta:
                    improved = True
                    break
                rho *= 10
            if not improved:
                # stationary for |c|^2 within the bounds: the gradient scaled by the distance to the nearer
                # bound (a component pushing a variable through the bound it sits at does not count)
                room = np.minimum(1.0, np.minimum(np.where(pr.has_l, gap_l, np.inf), np.where(pr.has_u, gap_u, np.inf)))
                stationary = np.abs(room * grad).max(initial=0.0) <= 1e-4 * theta
                return "Infeasible_Problem_Detected" if stationary and theta > 1e3 * self.opt.tol \
                    else "Restoration_Failed"
            w, theta = w_try, theta_try
            rho = max(1e-8, rho / 10)
            z_l, z_u = self.clip_multipliers(w, z_l, z_u, mu)
            if theta <= RESTORATION_DECREASE * theta_start and self.acceptable_to_filter(theta, phi_try):
                return w, z_l, z_u
        return "Restoration_Failed"


@dataclass
class _StepContext:
    """The point a step search leaves and what its acceptance needs."""

    w: np.ndarray
    y: np.ndarray
    z_l: np.ndarray
    z_u: np.ndarray
    gap_l: np.ndarray
    gap_u: np.ndarray
    theta0: float
    phi0: float
    slope: float
    mu: float
    tau: float
    theta_max: float
    theta_min: float


@dataclass(frozen=True)
class _Trial:
    """An accepted trial point, its (theta, phi) and how the filter accepted it ('f' or 'h')."""

    w: np.ndarray
    y: np.ndarray
    z_l: np.ndarray
    z_u: np.ndarray
    theta: float
    phi: float
    kind: str
    error: float = math.nan
    """The optimality error there (free-mode steps only)."""


def _better(a: _Trial, b: _Trial, nu: float) -> bool:
    """Whether trial a is better than b: it dominates b in (theta, phi), or neither dominates and its penalty
    merit phi + nu theta (nu the largest multiplier, at least 1) is lower."""
    if a.theta <= b.theta and a.phi <= b.phi:
        return True
    if b.theta <= a.theta and b.phi <= a.phi:
        return False
    return a.phi + nu * a.theta < b.phi + nu * b.theta


def _push_inside(w, low, up, push):
    """Move w strictly inside [low, up]: at least push max(1, |bound|) from a bound, and at most a fraction
    ``push`` of a two-sided box's width (IPOPT's bound_push and bound_frac)."""
    lo_gap = np.where(np.isfinite(low), push * np.maximum(1.0, np.abs(low)), 0.0)
    up_gap = np.where(np.isfinite(up), push * np.maximum(1.0, np.abs(up)), 0.0)
    both = np.isfinite(low) & np.isfinite(up)
    width = np.where(both, up - low, np.inf)
    lo_gap = np.minimum(lo_gap, push * width)
    up_gap = np.minimum(up_gap, push * width)
    w = np.where(np.isfinite(low), np.maximum(w, low + lo_gap), w)
    w = np.where(np.isfinite(up), np.minimum(w, up - up_gap), w)
    return w


def _ratio(value, slope, tau):
    """Largest t in (0, 1] with value - t slope >= (1 - tau) value (value > 0)."""
    shrinking = slope > 0
    if not np.any(shrinking):
        return 1.0
    return float(min(1.0, (tau * value[shrinking] / slope[shrinking]).min()))


def _line_max(gap_low, slope, L, tau, gap_up, U):
    """Largest t in (0, 1] on w - t slope that keeps the fraction tau of each bound distance."""
    return min(_ratio(gap_low[L], slope[L], tau), _ratio(gap_up[U], -slope[U], tau))


def _arc_ratio(value, first, second, tau):
    """Largest a in (0, pi / 2] with value - first sin(a) + second (1 - cos(a)) >= (1 - tau) value, per
    component in closed form: A + B sin(a) + C cos(a) >= 0 with A = tau value + second, B = -first,
    C = -second; the first root of R sin(a + phi) = -A (R = hypot(B, C), phi = atan2(C, B)) bounds a."""
    if value.size == 0:
        return math.pi / 2
    A = tau * value + second
    B, C = -first, -second
    R = np.hypot(B, C)
    hits = R > np.abs(A) * (1 + 1e-15)
    if not np.any(hits):
        return math.pi / 2
    A, B, C, R = A[hits], B[hits], C[hits], R[hits]
    phi = np.arctan2(C, B)
    base = np.arcsin(np.clip(-A / R, -1.0, 1.0))
    two_pi = 2 * math.pi
    roots = np.stack([np.mod(base - phi, two_pi), np.mod(math.pi - base - phi, two_pi)])
    roots = np.where(roots <= 1e-14, roots + two_pi, roots)
    return float(min(math.pi / 2, roots.min()))
