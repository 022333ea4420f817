"""The step searches: along the ellipse arc or the Newton line, with the filter's acceptance test and the
fraction to the boundary (a mixin of the solve)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nogo.solvers.interior_point.parameters import (
    BACKTRACKS,
    DELTA_SWITCH,
    EPS,
    ETA_PHI,
    GAMMA_PHI,
    GAMMA_THETA,
    KAPPA_FREE,
    KAPPA_SOC,
    S_PHI,
    S_THETA,
    SOC_MAX,
)


class Steps:
    """The step searches of a solve (mixed into :class:`~nogo.solvers.interior_point.loop.Solve`)."""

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
