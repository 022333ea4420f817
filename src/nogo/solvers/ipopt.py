"""IPOPT through ``casadi.nlpsol``, behind nogo's solver call."""

from __future__ import annotations

import casadi as ca
import numpy as np

from nogo.solvers.base import (
    CONVERGED,
    JACOBIAN_REGULARIZATION,
    JACOBIAN_REGULARIZATION_POWER,
    NLPResult,
    SolverOptions,
)

INTERRUPTED = ("NonIpopt_Exception_Thrown", "User_Requested_Stop")
"""IPOPT statuses of a solve stopped by Ctrl-C (CasADi catches the KeyboardInterrupt inside IPOPT and reports
it so; a pure-SX problem throws no other exception)."""


def ipopt_options(options: SolverOptions) -> dict:
    """From a good guess (an exact path, an earlier solution) a small, monotone barrier parameter keeps the
    point where it is; from a poor one IPOPT's adaptive strategy does better. With a solution's multipliers,
    a primal-dual warm start. The constraint regularisation at every iteration, as nogo's own solvers do
    (:data:`nogo.solvers.base.JACOBIAN_REGULARIZATION`: the transcription's rows are dependent on straight
    intervals)."""
    opts = {"max_iter": options.max_iter, "max_wall_time": options.max_seconds, "tol": options.tol,
            "acceptable_tol": 1e3 * options.tol, "print_level": 0, "sb": "yes", "perturb_always_cd": "yes",
            "jacobian_regularization_value": JACOBIAN_REGULARIZATION,
            "jacobian_regularization_exponent": JACOBIAN_REGULARIZATION_POWER}
    if options.warm:
        opts.update(mu_strategy="monotone", mu_init=1e-5)
    else:
        opts.update(mu_strategy="adaptive")
    if options.warm_multipliers:
        opts.update(warm_start_init_point="yes", warm_start_bound_push=1e-9, warm_start_mult_bound_push=1e-9,
                    warm_start_slack_bound_push=1e-9, mu_init=1e-7)
    return opts


class IpoptSolver:
    """IPOPT on one NLP (built once; each call is one solve)."""

    def __init__(self, nlp: dict, options: SolverOptions):
        opts = {"print_time": False, **{f"ipopt.{k}": v for k, v in ipopt_options(options).items()}}
        self._solver = ca.nlpsol("nogo_ipopt", "ipopt", nlp, opts)

    def __call__(self, x0, p, lbx, ubx, lbg, ubg, lam_x0=None, lam_g0=None) -> NLPResult:
        args = {"x0": x0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if lam_x0 is not None:
            args["lam_x0"] = lam_x0
        if lam_g0 is not None:
            args["lam_g0"] = lam_g0
        try:
            out = self._solver(**args)
        except RuntimeError as exc:  # an evaluation error inside CasADi: a failed solve, not a crash
            return NLPResult(np.asarray(x0, float), None, None, float("nan"),
                             f"error: {str(exc).splitlines()[0][:120]}", 0, False)
        stats = self._solver.stats()
        status = str(stats.get("return_status", "unknown"))
        if status in INTERRUPTED:
            raise KeyboardInterrupt  # IPOPT stopped on Ctrl-C (CasADi turns it into a status): stop, do not retry
        return NLPResult(np.asarray(out["x"]).ravel(), np.asarray(out["lam_x"]).ravel(),
                         np.asarray(out["lam_g"]).ravel(), float(out["f"]), status,
                         int(stats.get("iter_count", 0)), status in CONVERGED)
