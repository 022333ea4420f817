"""The pseudo-spectral planner (``method="ps"``): guess, solve, verify between nodes, refine, report.

The derivation: the docs site, `derivations/ps-planner.md`."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from nogo.geometry import onto_disc, winding_angles
from nogo.planners.base import ConfiguredPlanner, plan_each
from nogo.planners.ps.config import PSConfig
from nogo.planners.ps.guess import guess_on_mesh, initial_guesses, initial_mesh, mesh_legs, node_route
from nogo.planners.ps.sampling import _speed_range, quadrature_length, sample_solution
from nogo.planners.ps.solve import ACCEPTABLE_SLACK, SOLVED, solve
from nogo.planners.ps.verify import TURN_TOLERANCE, check_between_nodes, judged_cut, refine, shift, turn_excess
from nogo.result import Plan, failed_plan, path_plan
from nogo.scenario import Scenario, with_start_unchecked
from nogo.shortest.routes import Route, sample_route
from nogo.vehicles.step import fixed_start_heading, initial_heading

REPLAN_MAX_ITER, REPLAN_REFINEMENTS = 100, 2
"""A receding-horizon replan's solver iterations and refinements: from the last solution a few tens suffice;
beyond these the replan gives up for a fresh plan."""


class PSPlanner(ConfiguredPlanner, config=PSConfig, method="ps"):
    """Multi-interval LGL pseudo-spectral planner for the free vehicle (a fixed ``start_heading`` pins the
    initial velocity's direction)."""

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings: np.ndarray | None = None) -> list[Plan]:
        """One solve per start (the NLP is built once and reused)."""
        return plan_each(self, scenario, starts, headings)

    def plan(self, scenario: Scenario, started: bool = False) -> Plan:
        """One path (``started``: within the budget already running, for a planner made inside another's)."""
        if not started:
            self._until = self._deadline()
        if self.config.oracle == "exact" and any(z.dynamic for z in scenario.zones):
            # the exact planner knows only zones that stand still from the start: no oracle where one moves
            blind = PSPlanner(self.config, self.method, oracle="none")
            blind._until = self._until
            plan = blind.plan(scenario, started=True)
            self.last_solution, self.last_guesses = blind.last_solution, blind.last_guesses
            return replace(plan, details=dict(plan.details, oracle="none (zones that move or appear)"))
        t0 = time.perf_counter()
        scenario = self.resolved(scenario)
        if self.config.to == "neighbourhood" and math.dist(scenario.start, scenario.goal) <= scenario.goal_radius:
            points = np.array([scenario.start, scenario.start], dtype=float)  # there already
            return path_plan(self.method, points, np.zeros(2), time.perf_counter() - t0, status="trivial",
                             iterations=0)
        if math.dist(scenario.start, scenario.goal) <= 1e-9 * max((z.radius for z in scenario.zones), default=1.0):
            points = np.array([scenario.start, scenario.goal], dtype=float)  # no path to optimise
            return path_plan(self.method, points, np.zeros(2), time.perf_counter() - t0, status="trivial",
                             iterations=0)
        # the exact guess and the first mesh go round the zones themselves, not round the nodes' radius (the
        # docs' PS page: from that route the paper case took 108 IPOPT iterations for 11)
        start_from = initial_guesses(scenario, self.config.guess, self.config, shorten=not self.config.guess_as_is)
        guesses, how, warm, corners = start_from.polylines, start_from.note, start_from.good, start_from.corners
        self.last_guesses = tuple(guesses)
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
        for k, guess in enumerate(guesses):
            if k and self._spent():
                extra["over_budget"] = f"{len(guesses) - k} of {len(guesses)} guesses left unsolved"
                break
            result = self._solve_refined(scenario, guess, warm, self.intervals(guess, shape), shape, corners)
            if best is None or _better(result, best):
                best = result
        if guesses and isinstance(self.config.init, Plan) and warm and best["sol"].converged \
                and best["sol"].status not in SOLVED and not self._spent():
            # the small barrier parameter did not suit this rollout after all (a stop at the acceptable level
            # short of the optimum; a failure is solved cold in _solve_mesh): once more from it, cold, and the
            # better kept
            again = self._solve_refined(scenario, guesses[0], False, self.intervals(guesses[0], shape), shape,
                                        corners)
            extra["retried_cold"] = best["sol"].status
            best = _keep_better(best, again, prefer_new=not best["sol"].converged)
        if guesses and isinstance(self.config.init, Plan) and best["sol"].converged and best["penetration"] > 0 \
                and not self._spent():
            # a rollout is a rougher guess than an exact route: a curve that still cuts a zone after its
            # refinements is solved once more from it on twice the intervals
            finer = 2 * self.intervals(guesses[0], shape)
            again = self._solve_refined(scenario, guesses[0], warm, finer, shape, corners)
            best, extra["retried_with_intervals"] = _keep_better(best, again, prefer_new=True), finer
        plan = None if best is None else self._to_plan(scenario, best)
        if sides is not None and not self._spent() and (best is None or not best["sol"].converged
                                                        or not _same_sides(scenario, plan.points, route_sides)):
            # the route itself (the ``init="exact"`` solve) where a guess was on the other side or the answer
            # (its polyline) ended there, or nothing converged; the better kept
            again = self._solve_refined(scenario, sides, True, self.intervals(sides, None))
            extra["from_route"] = "kept" if best is not None and not _better(again, best) else "better"
            best = again if best is None else _keep_better(best, again)
            plan = self._to_plan(scenario, best)
        if not plan.success and self._spent():
            plan = replace(plan, reason="over_budget")
        return replace(plan, compute_seconds=time.perf_counter() - t0,
                       details=dict(plan.details, init=how, n_guesses=n_guesses, **extra))

    last_solution = None
    """The solution of the last plan this planner returned (None where it failed; where the budget ran out, the
    converged one it was refining): :meth:`replan` starts there."""
    last_guesses: tuple = ()
    """The last plan's initial guesses (routes or polylines), for a caller that needs a path while PS has none."""
    _until: float | None = None
    """When the running plan's budget is spent (``time.perf_counter``), None: no budget."""

    def _deadline(self) -> float | None:
        return None if self.config.budget is None else time.perf_counter() + self.config.budget

    def _spent(self) -> bool:
        """Whether the running plan's budget is spent."""
        return self._until is not None and time.perf_counter() >= self._until

    def replan(self, scenario: Scenario, elapsed: float) -> Plan | None:
        """Receding horizon: the plan from the scenario's start (the vehicle's pose ``elapsed`` seconds after
        this planner's last plan began), solved from that plan's solution shifted by ``elapsed``; None where
        there is none or that does not give a verified path."""
        t0 = time.perf_counter()
        sol = self.last_solution
        shifted = None if sol is None else shift(sol, elapsed, self.config.n_nodes)
        self.last_solution = None
        if shifted is not None:
            resolved = self.resolved(scenario)
            quick = PSPlanner(self.config, self.method, max_iter=min(self.config.max_iter, REPLAN_MAX_ITER),
                              max_refinements=min(self.config.max_refinements, REPLAN_REFINEMENTS))
            quick._until = self._deadline()
            best = quick._refined(resolved, *shifted, True)
            if best["sol"].converged and (best["penetration"] <= 0 or quick._spent()):
                plan = quick._to_plan(resolved, best)
                self.last_solution = quick.last_solution
                if plan.success:
                    return replace(plan, compute_seconds=time.perf_counter() - t0,
                                   details=dict(plan.details, init=f"the last solution, {elapsed:g} s on"))
        return None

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
        """The exact route of the same vehicle to the same end (:func:`nogo.planners.ps.guess.node_route`, round
        the zones themselves), in its two roles: the route the first mesh
        follows (``mesh="route"``, whatever the guess, so that every guess solves the same NLP; None: along the
        guess itself) and, for a Plan as the guess, the route whose side of each zone the global optimum takes
        (None: not checked); both are None where no route exists."""
        cfg = self.config
        if cfg.oracle == "none" or (isinstance(cfg.init, str) and cfg.mesh == "guess"):
            return None, None
        route = node_route(scenario, cfg, 0.0)  # round the zones themselves, as the exact guess (docs: PS page)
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
        return self._refined(scenario, *self.first_mesh(scenario, guess, n_intervals, shape, corners), warm)

    def _refined(self, scenario: Scenario, fractions, x, u, tf, warm: bool) -> dict:
        """Solve from (x, u, t_f) on the mesh ``fractions``, then verify and refine."""
        cfg = self.config
        iterations, seconds, refinements, phases, unfinished = 0, 0.0, 0, [], None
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
            if self._spent():  # the refined mesh, for a replan to go on from
                f, x, u, tf = refine(sol, bad, cfg.n_nodes)
                unfinished = replace(sol, fractions=f, x=x, u=u, tf=tf, multipliers=None, status="refined")
                break
            refinements += 1
            fractions, x, u, tf = refine(sol, bad, cfg.n_nodes)
            warm = True
        if not sol.converged:
            depth = math.nan
        return {"sol": sol, "iterations": iterations, "solve_seconds": seconds, "refinements": refinements,
                "penetration": depth, "phases": phases, "polyline": polyline, "unfinished": unfinished}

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
        if not first.converged and warm and not self._spent():
            # the small barrier parameter did not suit this guess (rare: the max-speed model from an exact
            # guess can cycle to the iteration limit): once more from it, cold
            first = run(cfg.speed, x, u, tf, False)
        if first.converged and first.status not in SOLVED:  # stopped at its acceptable level: go on from there
            again = run(cfg.speed, first.x, first.u, first.tf, True, first.multipliers)
            if again.status in SOLVED and again.tf <= first.tf * (1 + ACCEPTABLE_SLACK):
                return again, steps
        if first.converged or cfg.speed == "max" or cfg.drives.limits_turns or self._spent():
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
        self.last_solution = best.get("unfinished") or (sol if sol.converged else None)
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
