"""Multi-interval LGL transcription of the minimum-time problem (the paper's eqs. 14-17) as a CasADi NLP, for
any solver of :mod:`nogo.solvers` (IPOPT, the arc-search interior-point method).

The derivation: the docs site, `derivations/transcription.md`."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from nogo.planners.ps.lgl import lgl_diff_matrix, lgl_nodes, lgl_weights


@dataclass(frozen=True)
class Layout:
    """Where each quantity sits in the decision vector z = [X (n_global x 4), U (n_intervals x n x 2), t_f]."""

    n_intervals: int
    n_nodes: int
    n_zones: int

    @property
    def n_global(self) -> int:
        """Distinct state nodes: intervals share their end nodes."""
        return self.n_intervals * (self.n_nodes - 1) + 1

    @property
    def n_controls(self) -> int:
        return self.n_intervals * self.n_nodes

    @property
    def size(self) -> int:
        return 4 * self.n_global + 2 * self.n_controls + 1

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """X (n_global, 4), U (n_intervals, n_nodes, 2), t_f from a decision vector."""
        nx = 4 * self.n_global
        x = np.asarray(z[:nx]).reshape(self.n_global, 4)
        u = np.asarray(z[nx:nx + 2 * self.n_controls]).reshape(self.n_intervals, self.n_nodes, 2)
        return x, u, float(z[-1])

    def join(self, x: np.ndarray, u: np.ndarray, tf: float) -> np.ndarray:
        return np.concatenate([np.ravel(x), np.ravel(u), [tf]])

    def interval_rows(self, i: int) -> slice:
        """Global node indices of interval i."""
        return interval_rows(i, self.n_nodes)


def interval_rows(i: int, n_nodes: int) -> slice:
    """Global node indices of interval i, whose last node is the first of interval i + 1."""
    return slice(i * (n_nodes - 1), i * (n_nodes - 1) + n_nodes)


def per_interval(values: np.ndarray, n_intervals: int, n_nodes: int) -> np.ndarray:
    """Values at the global nodes, repeated per interval: shape (n_intervals, n_nodes, ...)."""
    return np.stack([values[interval_rows(i, n_nodes)] for i in range(n_intervals)])


def _node_fractions(fractions, n_intervals: int, n_nodes: int):
    """The global nodes' times as fractions of t_f (a column, symbolic in the mesh's fractions)."""
    half = (ca.DM(lgl_nodes(n_nodes)) + 1) / 2
    rows = [fractions[0]]
    for i in range(n_intervals):
        rows.append(fractions[i] + half[1:] * (fractions[i + 1] - fractions[i]))
    return ca.vertcat(*rows)


@dataclass(frozen=True, eq=False)
class Transcription:
    """A built NLP (CasADi's dict of SX ``x``, ``p``, ``f``, ``g``), its constraint bounds and the layout.
    Compared and hashed by identity: :func:`build` returns one object per mesh size."""

    layout: Layout
    nlp: dict
    lbg: np.ndarray
    ubg: np.ndarray


def parameters(centers: np.ndarray, radii: np.ndarray, fractions: np.ndarray, u_max: float,
               curvature: float = 0.0, goal=(0.0, 0.0), goal_radius: float = 0.0, velocities=None,
               active=None) -> np.ndarray:
    """The parameter vector: zone centres and radii (scaled), interval fractions, u_max, the largest
    curvature, the goal and its radius (scaled; the last three used only by the models that need them); for a
    ``moving`` transcription, the zones' velocities (scaled) and which zone binds at which node (1 or 0: a
    zone that appears later binds only at the nodes after it appears)."""
    extra = [] if velocities is None else [np.ravel(velocities), np.ravel(active)]
    return np.concatenate([np.ravel(centers), np.ravel(radii), np.ravel(fractions),
                           [u_max, curvature, goal[0], goal[1], goal_radius], *extra])


@lru_cache(maxsize=128)
def build(n_intervals: int, n_nodes: int, n_zones: int, speed_model: str, turn_limited: bool = False,
          to_neighbourhood: bool = False, moving: bool = False) -> Transcription:
    """Build the transcribed NLP for one mesh size; cached, so later solves only pay for the solver.
    ``moving``: the zones move at constant velocity, each node kept clear of a zone where it is at the node's
    time (a time-varying path constraint), and bind from a node on (:func:`parameters`)."""
    lay = Layout(n_intervals, n_nodes, n_zones)
    z = ca.SX.sym("z", lay.size)
    n_static = 3 * n_zones + n_intervals + 1 + 5
    p = ca.SX.sym("p", n_static + (2 * n_zones + n_zones * lay.n_global if moving else 0))
    nx = 4 * lay.n_global
    # ---- decision variables ----------------------------------------------------------------------------
    X = ca.reshape(z[:nx], 4, lay.n_global).T                       # rows are nodes
    U = ca.reshape(z[nx:nx + 2 * lay.n_controls], 2, lay.n_controls).T
    tf = z[-1]
    centers = ca.reshape(p[:2 * n_zones], 2, n_zones).T
    radii = p[2 * n_zones:3 * n_zones]
    fractions = p[3 * n_zones:3 * n_zones + n_intervals + 1]
    u_max, curvature, goal, goal_radius = p[n_static - 5], p[n_static - 4], p[n_static - 3:n_static - 1], \
        p[n_static - 1]
    D = ca.DM(lgl_diff_matrix(n_nodes))
    g, lbg, ubg = [], [], []

    def add(expr, lo, hi):
        g.append(ca.vec(expr))
        k = expr.numel()
        lbg.append(np.full(k, lo))
        ubg.append(np.full(k, hi))

    # ---- dynamics, collocated in each interval ----------------------------------------------------------
    for i in range(n_intervals):
        rows = lay.interval_rows(i)
        Xi = X[rows.start:rows.stop, :]
        Ui = U[i * n_nodes:(i + 1) * n_nodes, :]
        half_h = tf * (fractions[i + 1] - fractions[i]) / 2
        add(D @ Xi[:, 0:2] - half_h * Xi[:, 2:4], 0.0, 0.0)
        add(D @ Xi[:, 2:4] - half_h * Ui, 0.0, 0.0)
    # ---- path constraints: each zone at every node, once -------------------------------------------------
    if moving:
        velocities = ca.reshape(p[n_static:n_static + 2 * n_zones], 2, n_zones).T
        active = ca.reshape(p[n_static + 2 * n_zones:], lay.n_global, n_zones)
        t = tf * _node_fractions(fractions, n_intervals, n_nodes)
    for j in range(n_zones):
        if moving:
            d2 = (X[:, 0] - centers[j, 0] - velocities[j, 0] * t) ** 2 \
                + (X[:, 1] - centers[j, 1] - velocities[j, 1] * t) ** 2
            add(active[:, j] * (d2 - radii[j] ** 2), 0.0, np.inf)
        else:
            d2 = (X[:, 0] - centers[j, 0]) ** 2 + (X[:, 1] - centers[j, 1]) ** 2
            add(d2 - radii[j] ** 2, 0.0, np.inf)
    # ---- speed model ------------------------------------------------------------------------------------
    v2 = X[:, 2] ** 2 + X[:, 3] ** 2
    if speed_model == "fixed":
        add(v2 - 1.0, 0.0, 0.0)
    elif speed_model == "max":
        add(v2 - 1.0, -np.inf, 0.0)
        add(U[:, 0] ** 2 + U[:, 1] ** 2 - u_max**2, -np.inf, 0.0)
    else:
        raise ValueError(f"speed model must be 'fixed' or 'max', got {speed_model!r}")
    # ---- turn limit: |V x U| <= |V|^3 curvature, at every control node (fixed speed: |V| = 1) ---------------
    if turn_limited:
        if speed_model != "fixed":
            raise ValueError("the turn-limited vehicle has a fixed speed")
        for i in range(n_intervals):
            rows = lay.interval_rows(i)
            Vi = X[rows.start:rows.stop, 2:4]
            Ui = U[i * n_nodes:(i + 1) * n_nodes, :]
            add(Vi[:, 0] * Ui[:, 1] - Vi[:, 1] * Ui[:, 0] - curvature, -np.inf, 0.0)
            add(Vi[:, 0] * Ui[:, 1] - Vi[:, 1] * Ui[:, 0] + curvature, 0.0, np.inf)
    # ---- the goal's neighbourhood (the goal itself is pinned through the bounds) -------------------------
    if to_neighbourhood:
        add((X[-1, 0] - goal[0]) ** 2 + (X[-1, 1] - goal[1]) ** 2 - goal_radius**2, -np.inf, 0.0)
    # ---- objective: eq. (15) with L = 1 and no Mayer term, i.e. t_f -------------------------------------
    w = lgl_weights(n_nodes)
    objective = sum(tf * (fractions[i + 1] - fractions[i]) / 2 * float(w.sum()) for i in range(n_intervals))
    nlp = {"x": z, "p": p, "f": objective, "g": ca.vertcat(*g)}
    return Transcription(lay, nlp, np.concatenate(lbg), np.concatenate(ubg))
