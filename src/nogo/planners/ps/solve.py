"""One solve of the transcription on a mesh, in scaled variables, by any solver of :mod:`nogo.solvers`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from nogo.planners.ps import transcription
from nogo.planners.ps.config import PSConfig
from nogo.planners.ps.guess import node_times
from nogo.scenario import Scenario
from nogo.solvers import make_solver
from nogo.solvers.base import NLPSolver, SolverOptions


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


# ----------------------------------------------------------------------------------------------------------
# Solve, verify, refine


@lru_cache(maxsize=256)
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
    (from a solve of the same mesh) make it a primal-dual warm start. Where a zone appears later, it binds at
    the nodes after it appears by the guess's times; a solution whose nodes fall otherwise is solved again
    from itself with the zone bound by its own times (a few rounds at most)."""
    active = _active(scenario, cfg, fractions, tf)
    sol = _solve_once(scenario, cfg, fractions, x, u, tf, speed, warm, multipliers, active)
    for _ in range(MASK_ROUNDS):
        if not sol.converged or active is None:
            break
        again = _active(scenario, cfg, fractions, sol.tf)
        if np.array_equal(again, active):
            break
        active = again
        more = _solve_once(scenario, cfg, fractions, sol.x, sol.u, sol.tf, speed, True, sol.multipliers, active)
        sol = replace(more, iterations=sol.iterations + more.iterations, seconds=sol.seconds + more.seconds)
    return sol


MASK_ROUNDS = 4
"""Most re-solves that move an appearing zone's first binding node."""


def _active(scenario: Scenario, cfg: PSConfig, fractions: np.ndarray, tf: float) -> np.ndarray | None:
    """Which zone binds at which global node (n_zones, n_global) at the times of a solution taking ``tf``;
    None where no zone moves or appears (the static transcription)."""
    if not any(z.dynamic for z in scenario.zones):
        return None
    t = node_times(fractions, cfg.n_nodes, tf)
    return np.array([t >= z.appears_at for z in scenario.zones], dtype=float)


def _solve_once(scenario: Scenario, cfg: PSConfig, fractions: np.ndarray, x: np.ndarray, u: np.ndarray,
                tf: float, speed: str, warm: bool, multipliers, active) -> Solution:
    n_i = len(fractions) - 1
    moving = active is not None
    tr = transcription.build(n_i, cfg.n_nodes, len(scenario.zones), speed, cfg.drives.limits_turns,
                             cfg.to == "neighbourhood", moving)
    solver = nlp_solver(tr, cfg.solver, solver_options(cfg, warm, multipliers is not None))
    lay = tr.layout
    R = _length_scale(scenario)
    V = scenario.speed
    T = R / V
    scale_x = np.array([R, R, V, V])
    scale_u = V * V / R
    centers = np.array([z.center for z in scenario.zones]) / R
    radii = np.array([z.radius for z in scenario.zones]) * (1 + cfg.node_margin) / R
    u_max = cfg.u_max_factor * V * V / min((z.radius for z in scenario.zones), default=R) / scale_u
    curvature = R / cfg.drives.turn_radius(scenario) if cfg.drives.limits_turns else 0.0
    velocities = np.array([z.velocity for z in scenario.zones]) / V if moving else None
    p = transcription.parameters(centers, radii, fractions, u_max, curvature, np.asarray(scenario.goal) / R,
                                 scenario.goal_radius / R, velocities, active)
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


def _length_scale(scenario: Scenario) -> float:
    """The length the NLP is scaled by: the largest zone's radius (a quarter of the way where there is none)."""
    return max((z.radius for z in scenario.zones),
               default=max(math.dist(scenario.start, scenario.goal) / 4, scenario.step_length))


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


SOLVED = ("Solve_Succeeded",)
"""A solver status that needs no second try from a rollout (not the acceptable level)."""
ACCEPTABLE_SLACK = 1e-5
"""A solve that stopped at the solver's acceptable level is continued from its primal-dual point; the
continued answer, converged to the full tolerance, replaces it unless its t_f is longer by more than this
(relative): the acceptable point's t_f can be a little shorter because it is a little less feasible."""
