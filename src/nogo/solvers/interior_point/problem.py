"""One NLP as the interior-point method sees it: its derivatives from CasADi through buffers, and its variables
and slacks with their bounds."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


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
