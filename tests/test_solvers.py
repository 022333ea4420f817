"""The NLP solvers (nogo.solvers): IPOPT, the arc-search interior-point method and its line-search twin, on
problems with published or closed-form optima, their failure statuses, and behind the PS planner."""

import math

import numpy as np
import pytest

ca = pytest.importorskip("casadi")

from nogo.errors import NogoError  # noqa: E402
from nogo.planners.ps.config import PSConfig  # noqa: E402
from nogo.solvers import SOLVERS, make_solver  # noqa: E402
from nogo.solvers.base import SolverOptions  # noqa: E402

OURS = ("arcsearch", "linesearch")
INF = np.inf


def _hs071():
    x = ca.SX.sym("x", 4)
    nlp = {"x": x, "f": x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
           "g": ca.vertcat(x[0] * x[1] * x[2] * x[3], ca.sumsqr(x))}
    # Hock & Schittkowski no. 71: the start violates the equality (an infeasible start)
    return nlp, dict(x0=[1, 5, 5, 1], lbx=[1] * 4, ubx=[5] * 4, lbg=[25, 40], ubg=[INF, 40]), \
        17.0140173, [1.0, 4.7429996, 3.8211500, 1.3794083]


def _hs035():
    x = ca.SX.sym("x", 3)
    f = 9 - 8 * x[0] - 6 * x[1] - 4 * x[2] + 2 * x[0] ** 2 + 2 * x[1] ** 2 + x[2] ** 2 + 2 * x[0] * x[1] \
        + 2 * x[0] * x[2]
    return {"x": x, "f": f, "g": x[0] + x[1] + 2 * x[2]}, \
        dict(x0=[0.5] * 3, lbx=[0] * 3, ubx=[INF] * 3, lbg=[-INF], ubg=[3]), 1 / 9, [4 / 3, 7 / 9, 4 / 9]


def _hs006():
    x = ca.SX.sym("x", 2)
    return {"x": x, "f": (1 - x[0]) ** 2, "g": 10 * (x[1] - x[0] ** 2)}, \
        dict(x0=[-1.2, 1], lbx=[-INF] * 2, ubx=[INF] * 2, lbg=[0], ubg=[0]), 0.0, [1.0, 1.0]


def _circle():
    # min x + y on the circle x^2 + y^2 = 2, with the bound x >= -0.5 active: closed form x = -0.5,
    # y = -sqrt(1.75); multipliers lam_g = 1 / (2 sqrt(1.75)), lam_x = -(1 + 2 x lam_g) on x
    x = ca.SX.sym("x", 2)
    return {"x": x, "f": x[0] + x[1], "g": x[0] ** 2 + x[1] ** 2}, \
        dict(x0=[1.0, 0.5], lbx=[-0.5, -INF], ubx=[INF, INF], lbg=[2], ubg=[2]), -0.5 - math.sqrt(1.75), \
        [-0.5, -math.sqrt(1.75)]


PROBLEMS = {"hs071": _hs071, "hs035": _hs035, "hs006": _hs006, "circle": _circle}


@pytest.mark.parametrize("name", SOLVERS)
@pytest.mark.parametrize("problem", sorted(PROBLEMS))
def test_known_optima(name, problem):
    nlp, args, f_star, x_star = PROBLEMS[problem]()
    out = make_solver(name, nlp, SolverOptions())(args["x0"], [], args["lbx"], args["ubx"], args["lbg"],
                                                  args["ubg"])
    assert out.converged, out.status
    assert out.f == pytest.approx(f_star, abs=1e-6)
    np.testing.assert_allclose(out.x, x_star, atol=1e-5)


@pytest.mark.parametrize("name", OURS)
def test_multipliers_follow_casadi_signs(name):
    """Our multipliers equal IPOPT's (CasADi's convention), so one solver's answer warm-starts another."""
    nlp, args, _, _ = _circle()
    solve = [make_solver(n, nlp, SolverOptions(tol=1e-9)) for n in ("ipopt", name)]
    ref, ours = (s(args["x0"], [], args["lbx"], args["ubx"], args["lbg"], args["ubg"]) for s in solve)
    lam_g = 1 / (2 * math.sqrt(1.75))
    np.testing.assert_allclose(ours.lam_g, [lam_g], atol=1e-6)
    np.testing.assert_allclose(ours.lam_g, ref.lam_g, atol=1e-6)
    np.testing.assert_allclose(ours.lam_x, [-(1 - lam_g), 0.0], atol=1e-6)


@pytest.mark.parametrize("name", OURS)
def test_failures_have_the_solvers_status(name):
    nlp, args, _, _ = _hs071()
    out = make_solver(name, nlp, SolverOptions(max_iter=2))(args["x0"], [], args["lbx"], args["ubx"],
                                                             args["lbg"], args["ubg"])
    assert not out.converged and out.status == "Maximum_Iterations_Exceeded" and out.iterations == 2
    x = ca.SX.sym("x", 1)
    # x + 1 = 0 with x >= 0: infeasible, the iterates go to the bound
    out = make_solver(name, {"x": x, "f": x[0] ** 2, "g": x[0] + 1}, SolverOptions())([1.0], [], [0], [INF], [0],
                                                                                      [0])
    assert not out.converged and out.status == "Infeasible_Problem_Detected"
    # an equality of fixed variables only that they break
    y = ca.SX.sym("y", 2)
    out = make_solver(name, {"x": y, "f": y[1] ** 2, "g": y[0] ** 2}, SolverOptions())([2, 1], [], [2, -INF], [2, INF],
                                                                                       [1], [1])
    assert not out.converged and out.status == "Infeasible_Problem_Detected"
    out = make_solver(name, {"x": y, "f": y[1], "g": y[0]}, SolverOptions())([0, 0], [], [1, 0], [0, 1], [0], [0])
    assert out.status == "Invalid_Bounds"


@pytest.mark.parametrize("name", OURS)
def test_fixed_variables_and_an_empty_equality_row(name):
    """|V|^2 = 1 on a pinned velocity: an equality row with no free variable, satisfied, must not make the
    KKT matrix singular; the fixed variable's multiplier closes stationarity."""
    y = ca.SX.sym("y", 3)
    nlp = {"x": y, "f": (y[1] - y[0]) ** 2 + y[2] ** 2, "g": ca.vertcat(y[0] ** 2, y[1] + y[2])}
    out = make_solver(name, nlp, SolverOptions())([1, 0, 0], [], [1, -INF, -INF], [1, INF, INF], [1, 1], [1, 1])
    assert out.converged, out.status
    # min (y1 - 1)^2 + y2^2 with y1 + y2 = 1: y1 = 1, y2 = 0
    np.testing.assert_allclose(out.x, [1, 1, 0], atol=1e-6)
    assert out.lam_x[0] == pytest.approx(2 * (out.x[1] - out.x[0]) - 2 * out.lam_g[0] * out.x[0], abs=1e-6)


def test_solver_is_a_checked_option():
    with pytest.raises(NogoError, match="solver"):
        PSConfig(solver="newton")


def test_buffered_calls_match_casadis_own():
    """The buffered evaluation (CasADi's low-overhead interface) and its fallback (the ordinary call) give
    CasADi's own values, and a second call does not change what the first returned."""
    from nogo.solvers.interior_point.problem import _Buffered
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    fn = ca.Function("f", [x, p], [ca.vertcat(ca.sin(x) * p[0], ca.sumsqr(x) + p[1])])
    buffered = _Buffered(fn)
    a = buffered(np.array([0.1, 0.2, 0.3]), np.array([2.0, 1.0]))
    expected = fn([0.1, 0.2, 0.3], [2.0, 1.0]).full().ravel()
    np.testing.assert_array_equal(a, expected)
    b = buffered(np.array([1.0, 2.0, 3.0]), np.array([0.5, 0.0]))
    np.testing.assert_array_equal(a, expected)  # a copy, not the buffer
    np.testing.assert_array_equal(b, fn([1.0, 2.0, 3.0], [0.5, 0.0]).full().ravel())
    buffered._eval = None  # a CasADi without ``Function.buffer``
    np.testing.assert_array_equal(buffered(np.array([1.0, 2.0, 3.0]), np.array([0.5, 0.0])), b)


@pytest.mark.slow  # 5 s: two failed warm solves first
def test_a_failed_warm_solve_is_retried_cold():
    """Turn-limited, from (-160, -460) headed at the goal (a 72-unit straight path): from the exact guess the
    warm solve stalls infeasible (Restoration_Failed); the cold rerun from the same point solves it, to
    IPOPT's t_f, the straight-line time |start - goal| / speed."""
    from nogo.planners import plan
    from nogo.planners.ps.planner import PSPlanner
    from nogo.scenario import Scenario
    s = Scenario().with_start(-160.0, -460.0)
    ref = plan(s, planner=PSPlanner(solver="ipopt", init="exact", vehicle="turn-limited"))
    assert ref.travel_time == pytest.approx(math.dist(s.start, s.goal) / s.speed, rel=1e-8)
    for name in OURS:
        ours = plan(s, planner=PSPlanner(solver=name, init="exact", vehicle="turn-limited"))
        assert ours.success, (name, ours.reason)
        assert ours.travel_time == pytest.approx(ref.travel_time, rel=1e-6), name


@pytest.mark.parametrize("start, init", [((400, 400), "exact"),
                                         pytest.param((500, -250), "exact", marks=pytest.mark.slow),  # 2.5 s
                                         ((0, 250), "exact"), ((-500, -250), "straight"),
                                         ((240, -120), "straight"),  # apart by 2.4e-6 on a uniform first mesh
                                         pytest.param((400, 400), "straight", marks=pytest.mark.slow)])  # 12-30 s
def test_ps_our_solvers_agree_with_ipopt(start, init):
    """PS problems solved by both of our variants to IPOPT's t_f (1e-6 relative): the paper's case, a start
    whose path is straight (dependent rows: the regularised KKT matrix), one that wraps the zone, and
    straight-line guesses (the free barrier mode, which from the paper's start also falls back to the
    monotone one); IPOPT's answer itself within 1e-3 of the exact optimum."""
    from nogo.planners import exact_lengths, plan
    from nogo.planners.ps.planner import PSPlanner
    from nogo.scenario import Scenario
    s = Scenario().with_start(*start)
    ref = plan(s, planner=PSPlanner(solver="ipopt", init=init))
    assert ref.success
    assert ref.travel_time == pytest.approx(exact_lengths(s, [s.start])[0] / s.speed, rel=1e-3)
    for name in OURS:
        ours = plan(s, planner=PSPlanner(solver=name, init=init))
        assert ours.success, (name, ours.reason)
        assert ours.travel_time == pytest.approx(ref.travel_time, rel=1e-6), name


@pytest.mark.parametrize("x0", [[-1.3, -0.7], [-1.1, -0.9]])
@pytest.mark.parametrize("warm", [True, False])
def test_the_arc_takes_fewer_iterations_than_the_line_near_a_solution(x0, warm):
    """min x + y s.t. x^2 + y^2 = 2 (x = y = -1, multiplier 1/2) from near the solution. The full Newton step
    leaves a residual of second order in the step, and so does Yang's ellipse at its end (v + d + e); the arc
    to the central path's Taylor point v + d + e / 2 leaves one of third order, so arcsearch gets there in
    fewer iterations than linesearch (one fewer here; with Yang's ellipse alone, the same number)."""
    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": x[0] + x[1], "g": x[0] ** 2 + x[1] ** 2}
    out = {name: make_solver(name, nlp, SolverOptions(warm=warm))(x0, [], [-INF] * 2, [INF] * 2, [2], [2])
           for name in OURS}
    for res in out.values():
        assert res.status == "Solve_Succeeded" and np.allclose(res.x, [-1, -1], atol=1e-7)
        assert float(res.lam_g[0]) == pytest.approx(0.5, abs=1e-7)
    assert out["arcsearch"].iterations < out["linesearch"].iterations


@pytest.mark.parametrize("name", SOLVERS)
def test_dependent_equalities(name):
    """The same equality twice (a rank-deficient Jacobian, as on the transcription's straight intervals):
    min x^2 + y^2 s.t. x + y = 1, 2 x + 2 y = 2 has x = y = 1/2."""
    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": ca.sumsqr(x), "g": ca.vertcat(x[0] + x[1], 2 * x[0] + 2 * x[1])}
    out = make_solver(name, nlp, SolverOptions())([3.0, -1.0], [], [-INF] * 2, [INF] * 2, [1, 2], [1, 2])
    assert out.converged, out.status
    np.testing.assert_allclose(out.x, [0.5, 0.5], atol=1e-6)


def test_schur_factor_inertia_and_solve():
    """The KKT factorisation through the primal Schur complement: its inertia test says yes exactly when K
    has nw positive and ng negative eigenvalues (numpy's eigenvalues, an independent method), and its solve
    matches a dense solve, on random KKT matrices of one structure (equality and inequality rows, so slacks),
    definite and indefinite Hessians, small and large dc."""
    from nogo.solvers.interior_point.kkt import _KKTStructure
    from nogo.solvers.interior_point.problem import _Derivatives
    rng = np.random.default_rng(0)
    n, m = 7, 5
    x = ca.SX.sym("x", n)
    a = rng.normal(size=(m, n)) * (rng.uniform(size=(m, n)) < 0.6)
    nlp = {"x": x, "f": ca.sumsqr(ca.mtimes(rng.normal(size=(n, n)), x)) + ca.sum1(x ** 3),
           "g": ca.mtimes(a, x) + ca.sin(x[0]) * x[1]}
    d = _Derivatives(nlp)
    eq = np.array([True, True, False, True, False])
    kkt = _KKTStructure(d, np.arange(n), eq)
    checked = {True: 0, False: 0}
    for trial in range(200):
        h = rng.normal(size=(n, n))
        h = h + h.T + rng.uniform(-3, 6) * np.eye(n)
        hess_nz = h[d.hess_rows, d.hess_cols]
        jac_nz = rng.normal(size=d.jac_rows.size)
        diag = rng.uniform(0, 2, kkt.nw)
        dc = 10.0 ** rng.uniform(-8, 0)
        k = kkt.matrix(hess_nz, jac_nz, diag, dc).toarray()
        ev = np.linalg.eigvalsh(k)
        right = bool((ev > 0).sum() == kkt.nw and (ev < 0).sum() == kkt.ng)
        if np.abs(ev).min() < 1e-9 * np.abs(ev).max():
            continue  # too close to singular to say
        factor = kkt.factor(hess_nz, jac_nz, diag, dc)
        assert factor.inertia_ok == right, trial
        checked[right] += 1
        if right:
            rhs = rng.normal(size=kkt.n)
            np.testing.assert_allclose(factor.solve(rhs), np.linalg.solve(k, rhs), rtol=1e-8, atol=1e-8)
    assert min(checked.values()) > 20, checked  # both answers were tested


@pytest.mark.parametrize("name", OURS)
def test_ps_reports_the_solvers_failure(name):
    from nogo.planners import plan
    from nogo.planners.ps.planner import PSPlanner
    from nogo.scenario import Scenario
    p = plan(Scenario(), planner=PSPlanner(solver=name, max_iter=1))
    assert not p.success and p.reason == "solver_failed: Maximum_Iterations_Exceeded"
    assert all(ph["status"] == "Maximum_Iterations_Exceeded" for ph in p.details["phases"])
