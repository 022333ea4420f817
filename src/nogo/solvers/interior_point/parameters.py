"""The interior-point method's parameters: IPOPT's (Waechter & Biegler, 2006) where it has one, each with its role."""

from __future__ import annotations

import numpy as np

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
