"""One solve: its state (the iterate, the barrier parameter, the filter), the direction and the iteration loop."""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.sparse as sp

from nogo.solvers.base import (
    CONVERGED,
    JACOBIAN_REGULARIZATION,
    JACOBIAN_REGULARIZATION_POWER,
    NLPResult,
    SolverOptions,
)
from nogo.solvers.interior_point.kkt import _KKTStructure
from nogo.solvers.interior_point.parameters import (
    ACCEPTABLE_FACTOR,
    ACCEPTABLE_ITERATIONS,
    ARC_RATIO,
    DELTA_DECREASE,
    DELTA_FIRST,
    DELTA_GROW,
    DELTA_GROW_FIRST,
    DELTA_MAX,
    DELTA_MIN,
    EPS,
    FREE_MEMORY,
    KAPPA_CURVATURE,
    KAPPA_EPS,
    KAPPA_SIGMA,
    MONOTONE_FACTOR,
    MU_COLD,
    MU_MAX_FACTOR,
    MU_WARM,
    MU_WARM_MULTIPLIERS,
    MULTIPLIER_INIT_MAX,
    PUSH,
    PUSH_WARM_MULTIPLIERS,
    SCALE_MAX,
    TAU_MIN,
)
from nogo.solvers.interior_point.problem import _Derivatives, _Problem, _push_inside
from nogo.solvers.interior_point.restoration import Restoration
from nogo.solvers.interior_point.steps import Steps, _better, _StepContext


class Solve(Steps, Restoration):
    """The state of one solve (the iterate, the barrier parameter, the filter) and its iterations."""

    def __init__(self, d: _Derivatives, arc: bool, prob: _Problem, kkt: _KKTStructure, x, p, lam_x0, lam_g0,
                 options: SolverOptions):
        self.d, self.opt, self.arc = d, options, arc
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
