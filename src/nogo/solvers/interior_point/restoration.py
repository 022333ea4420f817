"""The restoration phase: where no step is acceptable to the filter, a least-squares step towards feasibility
(a mixin of the solve)."""

from __future__ import annotations

import time

import numpy as np

from nogo.solvers.interior_point.parameters import (
    GAMMA_PHI,
    GAMMA_THETA,
    RESTORATION_DECREASE,
    RESTORATION_ITERATIONS,
    TAU_MIN,
)
from nogo.solvers.interior_point.steps import _line_max


class Restoration:
    """The restoration phase of a solve (mixed into :class:`~nogo.solvers.interior_point.loop.Solve`)."""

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
