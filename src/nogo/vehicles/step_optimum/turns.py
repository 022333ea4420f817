"""A local search for fewer steps: the turns of a path optimised for one step fewer (SLSQP), each answer judged."""

from __future__ import annotations

import numpy as np

from nogo.geometry import ZONE_TOLERANCE, segment_point_closest, segment_point_distance
from nogo.result import Plan, judge_path
from nogo.scenario import Scenario
from nogo.vehicles.step import initial_heading, step_vehicle


def optimise_turns(scenario: Scenario, actions: np.ndarray, target: int, tries: int) -> Plan | None:
    """A judged path of at most ``target`` steps, found by SLSQP over the turns (in [-max_turn, max_turn]):
    minimise the last segment's closest approach to the goal, every segment kept clear of every zone (its
    closest approach to the centre at least the radius) and every point inside the bounds, with the exact
    gradients of :class:`_TurnProblem`. Starts from the first ``target`` turns of ``actions``, then from
    seeded perturbations of them. Only finds; proves nothing."""
    from scipy.optimize import minimize  # heavy (0.5 s): only when a path is one step from its bound

    if target < 1 or tries < 1:
        return None
    a_max = scenario.max_turn
    problem = _TurnProblem(scenario)
    first = np.zeros(target)
    first[:min(target, len(actions))] = np.asarray(actions, dtype=float)[:target]
    rng = np.random.default_rng(0)
    for k in range(tries):
        guess = first if k == 0 else np.clip(first + rng.normal(0.0, 0.1 * a_max * k, target), -a_max, a_max)
        res = minimize(problem.miss, guess, jac=problem.miss_gradient, method="SLSQP",
                       bounds=[(-a_max, a_max)] * target,
                       constraints=[{"type": "ineq", "fun": problem.clear, "jac": problem.clear_jacobian}],
                       options={"maxiter": 200, "ftol": 1e-10})
        turns = np.clip(res.x, -a_max, a_max)
        found = _path(scenario, *_mid_path(scenario, turns))
        if found is not None:
            return found
    return None


class _TurnProblem:
    """The functions :func:`optimise_turns` hands SLSQP, with their exact gradients. Points p_k = p_0 + L sum_{i
    <= k} e(phi_i), phi_i = phi_0 + sum_{j <= i} d_j, so dp_k / dd_j = L (C_k - C_{j-1}) for j <= k (else 0),
    C_k = sum_{i <= k} e'(phi_i), e' = (-sin, cos); each closest approach moves as
    :func:`nogo.geometry.segment_point_closest` says."""

    def __init__(self, scenario: Scenario):
        self.length = scenario.step_length
        self.start = np.asarray(scenario.start, dtype=float)
        self.phi0 = initial_heading(scenario, scenario.start)
        self.goal = np.asarray(scenario.goal, dtype=float)
        self.centers = np.array([z.center for z in scenario.zones], dtype=float).reshape(-1, 2)
        self.radii = np.array([z.radius for z in scenario.zones]) + 10 * ZONE_TOLERANCE
        (self.x0, self.x1), (self.y0, self.y1) = scenario.bounds

    def points(self, d):
        """Points (n + 1, 2)."""
        phi = self.phi0 + np.cumsum(d)
        e = np.column_stack([np.cos(phi), np.sin(phi)])
        return self.start + np.vstack([np.zeros(2), self.length * np.cumsum(e, axis=0)])

    def points_jacobian(self, d):
        """Points (n + 1, 2) and their derivatives (n + 1, 2, n) with respect to the turns."""
        phi = self.phi0 + np.cumsum(d)
        e = np.column_stack([np.cos(phi), np.sin(phi)])
        pts = self.start + np.vstack([np.zeros(2), self.length * np.cumsum(e, axis=0)])
        c = np.vstack([np.zeros(2), np.cumsum(np.column_stack([-e[:, 1], e[:, 0]]), axis=0)])  # C_0 = 0
        n = len(d)
        k, j = np.arange(n + 1)[:, None], np.arange(n)[None, :]
        jac = self.length * (c[:, None, :] - c[None, :n, :]).transpose(0, 2, 1)  # [k, :, j] = L (C_k - C_j)
        return pts, np.where((j < k)[:, None, :], jac, 0.0)

    def miss(self, d):
        pts = self.points(d)
        return float(segment_point_distance(pts[-2], pts[-1], self.goal)[0, 0])

    def miss_gradient(self, d):
        pts, jac = self.points_jacobian(d)
        _, t, unit = segment_point_closest(pts[-2], pts[-1], self.goal)
        t, unit = t[0, 0], unit[0, 0]
        return unit @ ((1 - t) * jac[-2] + t * jac[-1])

    def clear(self, d):
        pts = self.points(d)
        zone = (segment_point_distance(pts[:-1], pts[1:], self.centers) - self.radii).ravel()
        return np.concatenate([zone, pts[1:, 0] - self.x0, self.x1 - pts[1:, 0], pts[1:, 1] - self.y0,
                               self.y1 - pts[1:, 1]])

    def clear_jacobian(self, d):
        pts, jac = self.points_jacobian(d)
        _, t, unit = segment_point_closest(pts[:-1], pts[1:], self.centers)  # (m, q), (m, q, 2)
        along = (1 - t)[..., None, None] * jac[:-1, None] + t[..., None, None] * jac[1:, None]  # (m, q, 2, n)
        zone = np.einsum("mqx,mqxn->mqn", unit, along).reshape(-1, len(d))
        return np.vstack([zone, jac[1:, 0], -jac[1:, 0], jac[1:, 1], -jac[1:, 1]])


def _mid_path(scenario: Scenario, actions: np.ndarray):
    traj = step_vehicle(scenario).drive(lambda pos, phi, k: np.full(len(pos), actions[k]), [scenario.start],
                                        [initial_heading(scenario, scenario.start)], len(actions))
    k = int(traj.n_steps[0])
    return traj.positions[0, :k + 1], traj.actions[0, :k]


def _path(scenario: Scenario, pts: np.ndarray, actions: np.ndarray) -> Plan | None:
    verdict = judge_path(scenario, pts, stop_at_goal=True)
    if not verdict.success:
        return None
    k = len(pts) - 1
    return Plan("step-optimum", pts, np.arange(k + 1) * scenario.dt, True, "reached", float(np.linalg.norm(
        np.diff(pts, axis=0), axis=1).sum()), k * scenario.dt, 0.0, {"steps": k, "actions": np.asarray(actions)})
