"""The pseudo-spectral planner (``method="ps"``): guess, solve, verify between nodes, refine, report.

The derivation: the docs site, `derivations/ps-planner.md`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from nogo.geometry import onto_disc, winding_angles
from nogo.planners.base import ConfiguredPlanner, plan_each
from nogo.planners.ps import transcription
from nogo.planners.ps.config import PSConfig
from nogo.planners.ps.guess import guess_on_mesh, initial_guesses, initial_mesh, mesh_legs, node_route
from nogo.planners.ps.lgl import interpolation_matrix, lgl_diff_matrix, lgl_nodes, lgl_weights
from nogo.planners.ps.transcription import interval_rows
from nogo.result import Plan, failed_plan, judge_path, path_plan
from nogo.scenario import Scenario, with_start_unchecked
from nogo.shortest.routes import Route, sample_route
from nogo.shortest.visibility import in_box
from nogo.solvers import make_solver
from nogo.solvers.base import NLPSolver, SolverOptions
from nogo.vehicles.step import fixed_start_heading, initial_heading


@dataclass(frozen=True)
class Solution:
    """One solve on one mesh, in length units and seconds."""

    fractions: np.ndarray
    x: np.ndarray        # (n_global, 4) states
    u: np.ndarray        # (n_intervals, n_nodes, 2) controls
    tf: float
    status: str
    iterations: int
    seconds: float
    converged: bool
    multipliers: tuple[np.ndarray, np.ndarray] | None = None
    """The solver's (lam_x, lam_g) at the answer, scaled; they warm-start a follow-up solve."""


class PSPlanner(ConfiguredPlanner, config=PSConfig, method="ps"):
    """Multi-interval LGL pseudo-spectral planner for the free vehicle (a fixed ``start_heading`` pins the
    initial velocity's direction)."""

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        """One solve per start (the NLP is built once and reused)."""
        return plan_each(self, scenario, starts, headings)

    def plan(self, scenario: Scenario) -> Plan:
        t0 = time.perf_counter()
        scenario = self.resolved(scenario)
        if self.config.to == "neighbourhood" and math.dist(scenario.start, scenario.goal) <= scenario.goal_radius:
            points = np.array([scenario.start, scenario.start], dtype=float)  # there already
            return path_plan(self.method, points, np.zeros(2), time.perf_counter() - t0, status="trivial",
                             iterations=0)
        if math.dist(scenario.start, scenario.goal) <= 1e-9 * max(z.radius for z in scenario.zones):
            points = np.array([scenario.start, scenario.goal], dtype=float)  # no path to optimise
            return path_plan(self.method, points, np.zeros(2), time.perf_counter() - t0, status="trivial",
                             iterations=0)
        start_from = initial_guesses(scenario, self.config.init, self.config, shorten=not self.config.guess_as_is,
                                     margin=self.config.node_margin)
        guesses, how, warm, corners = start_from.polylines, start_from.note, start_from.good, start_from.corners
        if not guesses:
            return failed_plan(self.method, scenario, "unreachable", time.perf_counter() - t0, init=how)
        best, extra, n_guesses = None, {}, len(guesses)
        shape, sides = self.mesh_routes(scenario)
        if sides is not None:
            # a local optimiser stays on the side of each zone its guess takes: a guess that passes a zone on
            # the other side than the exact route of the same vehicle (the global optimum's side) is left out,
            # and that route is solved instead (below)
            route_sides = _windings(scenario, sample_route(sides, scenario.speed, 0.1)[0])
            same = [g for g in guesses if _same_sides(scenario, g, route_sides)]
            if len(same) < len(guesses):
                extra["other_side"] = f"{len(guesses) - len(same)} of {len(guesses)} guesses"
            guesses = same
        for guess in guesses:
            result = self._solve_refined(scenario, guess, warm, self.intervals(guess, shape), shape, corners)
            if best is None or _better(result, best):
                best = result
        if guesses and isinstance(self.config.init, Plan) and warm and best["sol"].converged \
                and best["sol"].status not in SOLVED:
            # the small barrier parameter did not suit this rollout after all (a stop at the acceptable level
            # short of the optimum; a failure is solved cold in _solve_mesh): once more from it, cold, and the
            # better kept
            again = self._solve_refined(scenario, guesses[0], False, self.intervals(guesses[0], shape), shape,
                                        corners)
            extra["retried_cold"] = best["sol"].status
            best = _keep_better(best, again, prefer_new=not best["sol"].converged)
        if guesses and isinstance(self.config.init, Plan) and best["sol"].converged and best["penetration"] > 0:
            # a rollout is a rougher guess than an exact route: a curve that still cuts a zone after its
            # refinements is solved once more from it on twice the intervals
            finer = 2 * self.intervals(guesses[0], shape)
            again = self._solve_refined(scenario, guesses[0], warm, finer, shape, corners)
            best, extra["retried_with_intervals"] = _keep_better(best, again, prefer_new=True), finer
        plan = None if best is None else self._to_plan(scenario, best)
        if sides is not None and (best is None or not best["sol"].converged
                                  or not _same_sides(scenario, plan.points, route_sides)):
            # the route itself (the ``init="exact"`` solve) where a guess was on the other side or the answer
            # (its polyline) ended there, or nothing converged; the better kept
            again = self._solve_refined(scenario, sides, True, self.intervals(sides, None))
            extra["from_route"] = "kept" if best is not None and not _better(again, best) else "better"
            best = again if best is None else _keep_better(best, again)
            plan = self._to_plan(scenario, best)
        return replace(plan, compute_seconds=time.perf_counter() - t0,
                       details=dict(plan.details, init=how, n_guesses=n_guesses, **extra))

    def resolved(self, scenario: Scenario) -> Scenario:
        """The scenario with its start heading a number (``"auto"`` resolved: the transcription pins one), for
        the turn-limited vehicle by default at the goal; a turn radius it cannot follow is an error."""
        drives = self.config.drives
        scenario = drives.on(scenario)
        drives.check(scenario)
        heading = initial_heading(scenario, scenario.start) if drives.pins_heading else fixed_start_heading(scenario)
        return with_start_unchecked(scenario, scenario.start, heading)

    def first_mesh(self, scenario: Scenario, guess, n_intervals: int, shape: Route | None = None,
                   corners: float = 0.0):
        """The first NLP from one guess: its mesh (interval boundaries as fractions of t_f, placed along
        ``shape``, a route, or along the guess itself) and its starting point (x, u, t_f) on that mesh, the
        guess's corners up to ``corners`` rounded (:attr:`nogo.planners.ps.guess.Guesses.corners`)."""
        fractions = initial_mesh(guess if shape is None else shape, n_intervals)
        return (fractions, *guess_on_mesh(guess, fractions, self.config.n_nodes, scenario.speed, corners))

    def mesh_routes(self, scenario: Scenario) -> tuple[Route | None, Route | None]:
        """The exact route of the same vehicle to the same end, round the zones at the nodes' radius
        (:func:`nogo.planners.ps.guess.node_route`), in its two roles: the route the first mesh
        follows (``mesh="route"``; None: along the guess itself) and, for a Plan as the guess, the route whose
        side of each zone the global optimum takes (None: not checked). Neither is needed for the exact guess
        (the guess is that route); both are None where no route exists."""
        cfg = self.config
        if isinstance(cfg.init, str) and (cfg.init == "exact" or cfg.mesh == "guess"):
            return None, None
        route = node_route(scenario, cfg, cfg.node_margin)
        return (route if cfg.mesh == "route" else None), (route if isinstance(cfg.init, Plan) else None)

    def intervals(self, guess, shape: Route | None = None) -> int:
        """Intervals of the first mesh: ``n_intervals``, raised to one per leg of an exact guess (no jump in
        curvature inside an interval) or of the route that places the mesh (``shape``)."""
        cfg = self.config
        route = guess if isinstance(guess, Route) else shape
        return cfg.n_intervals if route is None else max(cfg.n_intervals, len(mesh_legs(route)))

    # ------------------------------------------------------------------------------------------------------
    def _solve_refined(self, scenario: Scenario, guess, warm: bool, n_intervals: int,
                       shape: Route | None = None, corners: float = 0.0) -> dict:
        """Solve from ``guess`` on a first mesh of ``n_intervals`` placed along ``shape`` (a route: its
        tangent points are interval boundaries; None: along the guess itself), its corners up to ``corners``
        rounded (:attr:`nogo.planners.ps.guess.Guesses.corners`), then verify and refine."""
        cfg = self.config
        fractions, x, u, tf = self.first_mesh(scenario, guess, n_intervals, shape, corners)
        iterations, seconds, refinements, phases = 0, 0.0, 0, []
        while True:
            polyline = None
            sol, steps = self._solve_mesh(scenario, fractions, x, u, tf, warm)
            phases.extend(steps)
            iterations += sum(st[2] for st in steps)
            seconds += sum(st[3] for st in steps)
            if not sol.converged:
                break
            depth, bad = check_between_nodes(scenario, sol, cfg)
            if cfg.drives.limits_turns:
                bad = sorted(set(bad) | set(turn_excess(scenario, sol, cfg)[1]))
            if not bad:
                bad, polyline = judged_cut(scenario, sol, cfg)
            if not bad or refinements >= cfg.max_refinements:
                break
            refinements += 1
            fractions, x, u, tf = refine(sol, bad, cfg.n_nodes)
            warm = True
        if not sol.converged:
            depth = math.nan
        return {"sol": sol, "iterations": iterations, "solve_seconds": seconds, "refinements": refinements,
                "penetration": depth, "phases": phases, "polyline": polyline}

    def _solve_mesh(self, scenario: Scenario, fractions, x, u, tf, warm: bool):
        """One solve; from a good guess (``warm``) that fails, once more cold. A stop at the acceptable level
        is continued from its primal-dual point. ``fixed`` (the free vehicle) that still fails (rare: a
        restoration failure on the |V| = speed equalities): the max-speed model from the same guess, whose
        answer (primal and dual) starts the fixed-speed model again."""
        cfg, steps = self.config, []

        def run(model, x, u, tf, warm, multipliers=None):
            sol = solve(scenario, cfg, fractions, x, u, tf, model, warm, multipliers)
            steps.append((model, sol.status, sol.iterations, sol.seconds))
            return sol

        first = run(cfg.speed, x, u, tf, warm)
        if not first.converged and warm:
            # the small barrier parameter did not suit this guess (rare: the max-speed model from an exact
            # guess can cycle to the iteration limit): once more from it, cold
            first = run(cfg.speed, x, u, tf, False)
        if first.converged and first.status not in SOLVED:  # stopped at its acceptable level: go on from there
            again = run(cfg.speed, first.x, first.u, first.tf, True, first.multipliers)
            if again.status in SOLVED and again.tf <= first.tf * (1 + ACCEPTABLE_SLACK):
                return again, steps
        if first.converged or cfg.speed == "max" or cfg.drives.limits_turns:
            return first, steps
        relaxed = run("max", x, u, tf, warm)
        if relaxed.converged:
            again = run("fixed", relaxed.x, relaxed.u, relaxed.tf, True, relaxed.multipliers)
            if again.converged:
                return again, steps
        return first, steps

    def _to_plan(self, scenario: Scenario, best: dict) -> Plan:
        """The solve as a Plan (its time is set by the caller)."""
        sol, cfg = best["sol"], self.config
        details = {"status": sol.status, "iterations": best["iterations"], "solve_seconds": best["solve_seconds"],
                   "mesh": {"n_intervals": len(sol.fractions) - 1, "n_nodes": cfg.n_nodes,
                            "fractions": sol.fractions.tolist()},
                   "refinements": best["refinements"], "penetration": best["penetration"], "speed": cfg.speed,
                   "vehicle": cfg.vehicle, "to": cfg.to,
                   "phases": [{"model": m, "status": st, "iterations": it, "seconds": sec}
                              for m, st, it, sec in best["phases"]]}
        if not sol.converged:
            return failed_plan(self.method, scenario, f"solver_failed: {sol.status}", **details)
        points, times = best["polyline"] or sample_solution(sol, cfg.n_nodes, scenario, cfg.clearance)
        if cfg.to == "neighbourhood":
            points[-1] = onto_disc(points[-1], scenario.goal, scenario.goal_radius)
        length = quadrature_length(sol, cfg.n_nodes)
        details["speed_range"] = [float(v) for v in _speed_range(sol)]
        details["initial_heading"] = math.atan2(sol.x[0, 3], sol.x[0, 2])
        if cfg.drives.limits_turns:
            details["turn_radius"] = cfg.drives.turn_radius(scenario)
            details["curvature_ratio"] = turn_excess(scenario, sol, cfg)[0]
        plan = path_plan(self.method, points, times, length=length, **details)
        if best["penetration"] > 0:  # the continuous path enters a zone between nodes
            return replace(plan, success=False, reason="entered_zone", travel_time=math.nan)
        if cfg.drives.limits_turns and details["curvature_ratio"] > 1 + TURN_TOLERANCE:
            return replace(plan, success=False, reason="turn_exceeded", travel_time=math.nan)
        return plan  # closer than the margin but outside: the judge's segment test on the polyline decides


def _windings(scenario: Scenario, points: np.ndarray) -> np.ndarray:
    """A polyline's winding angles round the scenario's zone centres."""
    return winding_angles(points, np.array([z.center for z in scenario.zones]))


def _same_sides(scenario: Scenario, points: np.ndarray, route_sides: np.ndarray) -> bool:
    """Whether a polyline passes every zone on the side the route does (``route_sides``: the route's winding
    angles): their winding angles round each zone's centre differ by less than pi."""
    return bool(np.all(np.abs(_windings(scenario, points) - route_sides) < math.pi))


def _keep_better(best: dict, again: dict, prefer_new: bool = False) -> dict:
    """The better of two solves (``again`` also where ``prefer_new``), with both solves' iterations and
    seconds."""
    totals = {"iterations": best["iterations"] + again["iterations"],
              "solve_seconds": best["solve_seconds"] + again["solve_seconds"]}
    return {**(again if prefer_new or _better(again, best) else best), **totals}


def _better(a: dict, b: dict) -> bool:
    ok_a = a["sol"].converged and a["penetration"] <= 0
    ok_b = b["sol"].converged and b["penetration"] <= 0
    if ok_a != ok_b:
        return ok_a
    return a["sol"].tf < b["sol"].tf


# ----------------------------------------------------------------------------------------------------------
# Solve, verify, refine


@lru_cache(maxsize=64)
def nlp_solver(tr: transcription.Transcription, name: str, options: SolverOptions) -> NLPSolver:
    """The solver of one built transcription, made once per (mesh, solver, options)."""
    return make_solver(name, tr.nlp, options)


def solver_options(cfg: PSConfig, warm: bool, warm_multipliers: bool) -> SolverOptions:
    """From a good guess (the exact path, or an earlier solution) the solvers start with a small barrier
    parameter; with a solution's multipliers, a primal-dual warm start."""
    return SolverOptions(max_iter=cfg.max_iter, max_seconds=cfg.max_seconds, tol=cfg.tol, warm=warm,
                         warm_multipliers=warm_multipliers)


def solve(scenario: Scenario, cfg: PSConfig, fractions: np.ndarray, x: np.ndarray, u: np.ndarray,
          tf: float, speed: str, warm: bool, multipliers=None) -> Solution:
    """One solve from the guess (x, u, tf) on the mesh ``fractions``, in scaled variables; ``multipliers``
    (from a solve of the same mesh) make it a primal-dual warm start."""
    n_i = len(fractions) - 1
    tr = transcription.build(n_i, cfg.n_nodes, len(scenario.zones), speed, cfg.drives.limits_turns,
                             cfg.to == "neighbourhood")
    solver = nlp_solver(tr, cfg.solver, solver_options(cfg, warm, multipliers is not None))
    lay = tr.layout
    R = max(z.radius for z in scenario.zones)
    V = scenario.speed
    T = R / V
    scale_x = np.array([R, R, V, V])
    scale_u = V * V / R
    centers = np.array([z.center for z in scenario.zones]) / R
    radii = np.array([z.radius for z in scenario.zones]) * (1 + cfg.node_margin) / R
    u_max = cfg.u_max_factor * V * V / min(z.radius for z in scenario.zones) / scale_u
    curvature = R / cfg.drives.turn_radius(scenario) if cfg.drives.limits_turns else 0.0
    p = transcription.parameters(centers, radii, fractions, u_max, curvature, np.asarray(scenario.goal) / R,
                                 scenario.goal_radius / R)
    lbx, ubx = _variable_bounds(scenario, lay, R, tf / T, cfg.to == "goal")
    z0 = np.clip(lay.join(x / scale_x, u / scale_u, tf / T), lbx, ubx)
    lam_x0, lam_g0 = (multipliers[0], multipliers[1][:len(tr.lbg)]) if multipliers is not None else (None, None)
    t0 = time.perf_counter()
    out = solver(z0, p, lbx, ubx, tr.lbg, tr.ubg, lam_x0, lam_g0)
    seconds = time.perf_counter() - t0
    duals = (out.lam_x, out.lam_g) if out.lam_x is not None else None
    xs, us, tfs = lay.split(out.x)
    return Solution(fractions, xs * scale_x, us * scale_u, tfs * T, out.status, out.iterations, seconds,
                    out.converged, duals)


def _variable_bounds(scenario: Scenario, lay, R: float, tf_guess: float, pin_goal: bool = True):
    """Positions inside the scenario's bounds, speeds within 2 |V| per axis (loose: never active), start and
    goal (and a fixed start heading) pinned, t_f between half the straight-line time (to the goal, or to its
    neighbourhood) and far above the guess."""
    (x0, x1), (y0, y1) = scenario.bounds
    n = lay.n_global
    lbx, ubx = np.full(lay.size, -np.inf), np.full(lay.size, np.inf)
    lbx[:4 * n] = np.tile([x0 / R, y0 / R, -2.0, -2.0], n)
    ubx[:4 * n] = np.tile([x1 / R, y1 / R, 2.0, 2.0], n)
    lbx[0:2] = ubx[0:2] = np.asarray(scenario.start) / R
    if pin_goal:
        lbx[4 * (n - 1):4 * (n - 1) + 2] = ubx[4 * (n - 1):4 * (n - 1) + 2] = np.asarray(scenario.goal) / R
    if scenario.start_heading is not None:
        lbx[2] = ubx[2] = math.cos(scenario.start_heading)
        lbx[3] = ubx[3] = math.sin(scenario.start_heading)
    straight = max(math.dist(scenario.start, scenario.goal) - (0.0 if pin_goal else scenario.goal_radius), 0.0) / R
    lbx[-1], ubx[-1] = 0.5 * straight, max(50.0 * tf_guess, 2.0 * straight, 1e-6)
    return lbx, ubx


def interval_polynomials(sol: Solution, n_nodes: int, n_points: int):
    """Dense samples of each interval's collocating polynomial: list of (times, positions)."""
    tau = lgl_nodes(n_nodes)
    at = np.linspace(-1.0, 1.0, n_points)
    m = interpolation_matrix(tau, at)
    out = []
    for i in range(len(sol.fractions) - 1):
        rows = interval_rows(i, n_nodes)
        a, b = sol.fractions[i], sol.fractions[i + 1]
        out.append((sol.tf * (a + (at + 1) / 2 * (b - a)), m @ sol.x[rows, 0:2]))
    return out


def check_between_nodes(scenario: Scenario, sol: Solution, cfg: PSConfig) -> tuple[float, list[int]]:
    """Deepest entry of the continuous path into any zone (r - closest distance, length units; <= 0 when
    clear) and the intervals whose curve comes closer than r (1 + clearance) or leaves the bounds (the nodes
    keep to both; a curve that turns sharply between them, as a free vehicle's whose start heading is pinned
    towards a side of the bounds, may not)."""
    depth, bad = -math.inf, []
    box = _start_in_bounds(scenario)  # from a start outside them no refinement brings the path inside
    for i, (_, pos) in enumerate(interval_polynomials(sol, cfg.n_nodes, cfg.dense)):
        for z in scenario.zones:
            dist = np.linalg.norm(pos - np.asarray(z.center), axis=1).min()
            depth = max(depth, z.radius - dist)
            if dist < z.radius * (1 + cfg.clearance) and i not in bad:
                bad.append(i)
        if box and i not in bad and not in_box(pos, scenario.bounds).all():
            bad.append(i)
    return depth, bad


def _start_in_bounds(scenario: Scenario) -> bool:
    """Whether the start lies in the closed bounds (a map plans starts beyond them, which the judge then fails
    at the start whatever the path)."""
    return bool(in_box(np.array([scenario.start]), scenario.bounds)[0])


def judged_cut(scenario: Scenario, sol: Solution, cfg: PSConfig) -> tuple[list[int], tuple]:
    """The interval (as a list of one, or none) where the polyline the plan returns
    (:func:`sample_solution`, returned too) first enters a zone or leaves the bounds by the judge's segment
    test. The curve
    check above samples each interval at ``dense`` points and can miss a closest approach between them (by
    up to h^2 kappa / 8 for samples h apart: hundredths of a length unit on a long interval), and the
    polyline's spacing rests on it; the judge decides the plan, so the refinement asks it too."""
    points, times = sample_solution(sol, cfg.n_nodes, scenario, cfg.clearance)
    verdict = judge_path(scenario, points, stop_at_goal=False)
    if verdict.reason not in ("entered_zone", "out_of_bounds") or verdict.segment < 0 \
            or (verdict.reason == "out_of_bounds" and not _start_in_bounds(scenario)):
        return [], (points, times)
    k = min(verdict.segment, len(times) - 2)
    middle = (times[k] + times[k + 1]) / 2
    return [int(np.clip(np.searchsorted(sol.tf * sol.fractions, middle) - 1, 0, len(sol.fractions) - 2))], \
        (points, times)


SOLVED = ("Solve_Succeeded",)
"""A solver status that needs no second try from a rollout (not the acceptable level)."""
ACCEPTABLE_SLACK = 1e-5
"""A solve that stopped at the solver's acceptable level is continued from its primal-dual point; the
continued answer, converged to the full tolerance, replaces it unless its t_f is longer by more than this
(relative): the acceptable point's t_f can be a little shorter because it is a little less feasible."""

TURN_TOLERANCE = 1e-3
"""Relative excess of curvature over 1 / turn radius that a turn-limited PS curve may show between its nodes
(the bound is imposed at the nodes); beyond it the interval is refined, and the plan fails if it stays."""


def turn_excess(scenario: Scenario, sol: Solution, cfg: PSConfig) -> tuple[float, list[int]]:
    """Largest curvature times the turn radius of the collocating polynomials (sampled densely in every
    interval), and the intervals where it exceeds 1 + TURN_TOLERANCE."""
    tau, dense = lgl_nodes(cfg.n_nodes), np.linspace(-1.0, 1.0, cfg.dense)
    m, diff = interpolation_matrix(tau, dense), lgl_diff_matrix(cfg.n_nodes)
    worst, bad = 0.0, []
    for i in range(len(sol.fractions) - 1):
        nodes = sol.x[interval_rows(i, cfg.n_nodes), 0:2]
        d1, d2 = m @ (diff @ nodes), m @ (diff @ diff @ nodes)
        cross = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        ratio = float((cross / np.maximum(np.linalg.norm(d1, axis=1), 1e-300) ** 3).max()) \
            * cfg.drives.turn_radius(scenario)
        worst = max(worst, ratio)
        if ratio > 1 + TURN_TOLERANCE:
            bad.append(i)
    return worst, bad


def refine(sol: Solution, bad: list[int], n_nodes: int):
    """Split the intervals in ``bad`` at their midpoints; the last solution, interpolated, is the guess. Each
    new interval lies inside one old one, whose polynomials give its states and controls (the controls the
    old interval's own, so that at a boundary each side keeps its own, as in the exact guess): a degree
    n_nodes - 1 polynomial restricted to a sub-interval is one of the same degree, so the guess meets the new
    mesh's collocated dynamics wherever the solution met the old one's."""
    f = list(sol.fractions)
    new = sorted(set(f) | {(f[i] + f[i + 1]) / 2 for i in bad})
    fractions = np.array(new)
    tau = lgl_nodes(n_nodes)
    x = np.empty(((len(fractions) - 1) * (n_nodes - 1) + 1, 4))
    u = np.empty((len(fractions) - 1, n_nodes, 2))
    for k in range(len(fractions) - 1):
        a, b = fractions[k], fractions[k + 1]
        i = min(int(np.searchsorted(sol.fractions, (a + b) / 2, side="right")) - 1, len(sol.fractions) - 2)
        lo, hi = sol.fractions[i], sol.fractions[i + 1]
        m = interpolation_matrix(tau, 2 * (a + (tau + 1) / 2 * (b - a) - lo) / (hi - lo) - 1)
        x[interval_rows(k, n_nodes)] = m @ sol.x[interval_rows(i, n_nodes)]
        u[k] = m @ sol.u[i]
    return fractions, x, u, sol.tf


MAX_POLYLINE_POINTS = 100_000
"""Most points a returned PS path has (the judge checks whatever is returned)."""


def sample_solution(sol: Solution, n_nodes: int, scenario: Scenario, clearance: float):
    """The path as a polyline, each interval sampled by what it passes near: a chord of an arc of length ds
    whose curvature is at most kappa strays at most ds^2 kappa / 8 from it, so chords of ds = sqrt(4 g / kappa)
    keep within half the interval's clearance g from the nearest zone (g >= clearance r once verified).
    Straight stretches and stretches far from every zone get few points; a small zone elsewhere adds none."""
    tau, dense = lgl_nodes(n_nodes), np.linspace(-1.0, 1.0, 64)
    m, diff = interpolation_matrix(tau, dense), lgl_diff_matrix(n_nodes)
    centers = np.array([z.center for z in scenario.zones])
    radii = np.array([z.radius for z in scenario.zones])
    n_intervals = len(sol.fractions) - 1
    cap = max(n_nodes, MAX_POLYLINE_POINTS // n_intervals)
    pts, times = [sol.x[:1, 0:2]], [np.zeros(1)]
    for i in range(n_intervals):
        nodes = sol.x[interval_rows(i, n_nodes), 0:2]
        pos, d1, d2 = m @ nodes, m @ (diff @ nodes), m @ (diff @ diff @ nodes)
        speed = np.linalg.norm(d1, axis=1)
        kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.maximum(speed, 1e-300) ** 3
        dist = np.linalg.norm(pos[:, None] - centers[None], axis=-1) - radii
        nearest = int(np.argmin(dist.min(axis=0)))
        gap = max(float(dist.min()), clearance * radii[nearest])
        arc = float(np.linalg.norm(np.diff(pos, axis=0), axis=1).sum())
        k_max = 2.0 * float(kappa.max())  # curvature may peak between the dense samples
        ds = math.sqrt(4.0 * gap / k_max) if k_max > 0 else arc
        n = min(max(n_nodes, math.ceil(arc / max(ds, 1e-300)) + 1), cap)
        (t, p), = interval_polynomials(_one_interval(sol, i, n_nodes), n_nodes, n)
        pts.append(p[1:])
        times.append(t[1:])
    return np.concatenate(pts), np.concatenate(times)


def _one_interval(sol: Solution, i: int, n_nodes: int) -> Solution:
    rows = interval_rows(i, n_nodes)
    return replace(sol, fractions=sol.fractions[i:i + 2], x=sol.x[rows], u=sol.u[i:i + 1])


def quadrature_length(sol: Solution, n_nodes: int) -> float:
    """Path length by eq. (15)'s quadrature: sum_i h_i / 2 sum_k w_k |V_ik|."""
    w = lgl_weights(n_nodes)
    total = 0.0
    for i in range(len(sol.fractions) - 1):
        rows = interval_rows(i, n_nodes)
        h = sol.tf * (sol.fractions[i + 1] - sol.fractions[i])
        total += h / 2 * float(w @ np.linalg.norm(sol.x[rows, 2:4], axis=1))
    return total


def _speed_range(sol: Solution) -> tuple[float, float]:
    v = np.linalg.norm(sol.x[:, 2:4], axis=1)
    return float(v.min()), float(v.max())
