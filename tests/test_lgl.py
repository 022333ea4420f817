import math

import numpy as np
import pytest

from nogo.planners.ps.lgl import interpolation_matrix, lgl_diff_matrix, lgl_nodes, lgl_weights


def test_three_nodes_known_values():
    assert lgl_nodes(3) == pytest.approx([-1.0, 0.0, 1.0])
    assert lgl_weights(3) == pytest.approx([1 / 3, 4 / 3, 1 / 3])
    assert lgl_diff_matrix(3) == pytest.approx(np.array([[-1.5, 2.0, -0.5], [-0.5, 0.0, 0.5], [0.5, -2.0, 1.5]]))


def test_five_nodes_known_values():
    a = math.sqrt(3 / 7)
    assert lgl_nodes(5) == pytest.approx([-1.0, -a, 0.0, a, 1.0], abs=1e-15)
    assert lgl_weights(5) == pytest.approx([1 / 10, 49 / 90, 32 / 45, 49 / 90, 1 / 10], abs=1e-15)
    d = lgl_diff_matrix(5)
    assert d[0, 0] == pytest.approx(-5.0) and d[-1, -1] == pytest.approx(5.0) and d[2, 2] == 0.0
    assert d[2] == pytest.approx([3 / 8, -1.33658458, 0.0, 1.33658458, -3 / 8], abs=1e-8)


@pytest.mark.parametrize("n", [3, 4, 5, 8, 12, 20])
def test_quadrature_exact_to_degree_2n_minus_3(n):
    tau, w = lgl_nodes(n), lgl_weights(n)
    for k in range(2 * n - 2):
        exact = (1 - (-1) ** (k + 1)) / (k + 1)
        assert w @ tau**k == pytest.approx(exact, abs=1e-12)
    # degree 2n - 2 is not: for P_{n-1}^2 the rule gives 2 / (n - 1), the integral is 2 / (2n - 1)
    p = np.polynomial.legendre.Legendre.basis(n - 1)
    assert w @ p(tau) ** 2 == pytest.approx(2 / (n - 1), rel=1e-12)


@pytest.mark.parametrize("n", [3, 4, 6, 10, 16])
def test_differentiation_exact_to_degree_n_minus_1(n):
    tau, d = lgl_nodes(n), lgl_diff_matrix(n)
    rng = np.random.default_rng(n)
    c = rng.normal(size=n)  # a random polynomial of degree n - 1
    p = np.polynomial.Polynomial(c)
    assert d @ p(tau) == pytest.approx(p.deriv()(tau), abs=1e-9 * max(1, abs(c).sum() * n * n))
    assert np.allclose(d @ np.ones(n), 0.0, atol=1e-12)


def test_interpolation_reproduces_polynomials_and_nodes():
    tau = lgl_nodes(7)
    p = np.polynomial.Polynomial([0.3, -1.0, 2.0, 0.5, -0.7, 0.1, 0.9])
    at = np.linspace(-1, 1, 33)
    assert interpolation_matrix(tau, at) @ p(tau) == pytest.approx(p(at), abs=1e-12)
    assert interpolation_matrix(tau, tau) == pytest.approx(np.eye(7))


def test_too_few_nodes():
    with pytest.raises(ValueError):
        lgl_nodes(1)
