"""Legendre-Gauss-Lobatto machinery: nodes, quadrature weights, differentiation and interpolation matrices.

For N nodes on [-1, 1]: tau_0 = -1, tau_{N-1} = 1 and the interior nodes are the roots of P'_{N-1};
w_k = 2 / (N (N - 1) P_{N-1}(tau_k)^2) (exact for polynomials of degree <= 2N - 3); D is the derivative of the
Lagrange interpolant at the nodes (exact for degree <= N - 1), as in the paper's eq. (15).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre


@lru_cache(maxsize=64)
def _lgl(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if n < 2:
        raise ValueError(f"LGL needs at least 2 nodes, got {n}")
    p = legendre.Legendre.basis(n - 1)
    interior = np.sort(p.deriv().roots().real) if n > 2 else np.array([])
    tau = np.concatenate([[-1.0], interior, [1.0]])
    dp = p.deriv()
    for _ in range(3):  # Newton polish of the interior roots of P'_{n-1}
        tau[1:-1] -= dp(tau[1:-1]) / dp.deriv()(tau[1:-1])
    pv = p(tau)
    w = 2.0 / (n * (n - 1) * pv**2)
    diff = tau[:, None] - tau[None, :]
    np.fill_diagonal(diff, 1.0)
    d = (pv[:, None] / pv[None, :]) / diff
    np.fill_diagonal(d, 0.0)
    d[0, 0], d[-1, -1] = -n * (n - 1) / 4.0, n * (n - 1) / 4.0
    for arr in (tau, w, d):
        arr.setflags(write=False)
    return tau, w, d


def lgl_nodes(n: int) -> np.ndarray:
    """The n LGL nodes on [-1, 1], ascending."""
    return _lgl(n)[0]


def lgl_weights(n: int) -> np.ndarray:
    """The n LGL quadrature weights (they sum to 2)."""
    return _lgl(n)[1]


def lgl_diff_matrix(n: int) -> np.ndarray:
    """The n x n LGL differentiation matrix D: (D f)(tau_j) = f'(tau_j) for polynomials of degree <= n - 1."""
    return _lgl(n)[2]


def interpolation_matrix(nodes: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Matrix M with (M f)_j = the Lagrange interpolant through (nodes, f) at ``at[j]`` (barycentric form)."""
    nodes, at = np.asarray(nodes, float), np.asarray(at, float)
    diff = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(diff, 1.0)
    bary = 1.0 / diff.prod(axis=1)
    delta = at[:, None] - nodes[None, :]
    exact = np.isclose(delta, 0.0, atol=1e-14)
    delta[exact] = 1.0
    m = bary[None, :] / delta
    m /= m.sum(axis=1, keepdims=True)
    rows = exact.any(axis=1)
    m[rows] = exact[rows].astype(float)
    return m
