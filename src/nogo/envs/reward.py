"""The paper's potential-field reward, eq. (8), with Table 1's weights, plus optional terminal terms.

R(P, A) = w1 N(P, P_f) - w2 sum_zones N(P, O) - w3 |A|^2, evaluated at the position P reached by the step and
the step's action A (in degrees by default, see ``RewardConfig.action_unit``; the env's action is radians).
"Normalized" N is read as the bivariate Gaussian density scaled to peak 1:
N(P, mu) = exp(-1/2 (P - mu)^T Sigma^-1 (P - mu)), so w1 is the reward at the destination itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nogo.errors import NogoError
from nogo.scenario import Scenario


@dataclass(frozen=True)
class RewardConfig:
    """Weights of eq. (8) (paper's Table 1) and the terminal terms, which the paper does not have (0 here)."""

    w1: float = 3000.0
    """Weight of the attractive field around the destination."""
    w2: float = 500.0
    """Weight of the repulsive field around each zone's centre."""
    w3: float = 1.5
    """Weight of the squared action |A|^2, A in ``action_unit``."""
    action_unit: str = "deg"
    """Unit of A in the penalty w3 |A|^2: ``deg`` (default) or ``rad``. The paper does not say; in radians
    the term is at most 1.5 * 0.52^2 = 0.4 against w1 = 3000 and could play no role, while the paper says it
    does (it discourages large turns, so shorter paths); in degrees a 30-degree turn costs 1350."""
    covariance: tuple[tuple[float, float], tuple[float, float]] = ((40000.0, 100.0), (100.0, 40000.0))
    """Covariance Sigma of both fields, length units squared (Table 1)."""
    goal_bonus: float = 0.0
    """Added on the step that reaches the goal's neighbourhood."""
    failure_penalty: float = 0.0
    """Subtracted on the step that enters a zone or leaves the bounds."""
    timeout_penalty: float = 0.0
    """Subtracted on the last step of an episode that ran out of steps (the paper counts not reaching the
    destination as a mission failure too)."""
    scale: float = 1.0
    """Multiplies the whole reward (a learner may want rewards near 1)."""

    def __post_init__(self) -> None:
        if self.action_unit not in ("deg", "rad"):
            raise NogoError(f"action_unit must be 'deg' or 'rad', got {self.action_unit!r}")


def potential(points: np.ndarray, means, covariance) -> np.ndarray:
    """Peak-1 Gaussian field exp(-1/2 d^T Sigma^-1 d) at each point (N, 2) about each mean (M, 2), d = P - mean;
    shape (N, M)."""
    d = np.asarray(points, dtype=float).reshape(-1, 1, 2) - np.asarray(means, dtype=float).reshape(1, -1, 2)
    (a, b), (c, e) = covariance
    det = a * e - b * c
    dx, dy = d[..., 0], d[..., 1]  # elementwise, so a point's value does not depend on the batch around it
    q = (e * dx * dx - (b + c) * dx * dy + a * dy * dy) / det  # d^T Sigma^-1 d for the 2 x 2 Sigma
    return np.exp(-0.5 * q)


def field_reward(config: RewardConfig, scenario: Scenario, points: np.ndarray) -> np.ndarray:
    """The position terms of eq. (8), w1 N(P, P_f) - w2 sum N(P, O), at each point (the paper's Fig. 2)."""
    n = potential(points, [scenario.goal, *(z.center for z in scenario.zones)], config.covariance)
    r = config.w1 * n[:, 0]
    for j in range(1, n.shape[1]):
        r = r - config.w2 * n[:, j]
    return r


def step_reward(config: RewardConfig, scenario: Scenario, points: np.ndarray, actions: np.ndarray,
                events: np.ndarray | None = None, timed_out: np.ndarray | None = None) -> np.ndarray:
    """Eq. (8) at the new positions ``points`` for ``actions`` (radians), plus the terminal terms for
    ``events`` (index into :data:`nogo.result.EVENTS`, -1 for none) and ``timed_out`` (bool), times ``scale``."""
    actions = np.asarray(actions, dtype=float).reshape(-1)
    if config.action_unit == "deg":
        actions = np.degrees(actions)
    r = field_reward(config, scenario, points) - config.w3 * actions**2
    if events is not None:
        events = np.asarray(events).reshape(-1)
        failed = (events == 0) | (events == 1)
        r = r + np.where(events == 2, config.goal_bonus, 0.0) - np.where(failed, config.failure_penalty, 0.0)
    if timed_out is not None:
        r = r - np.where(np.asarray(timed_out).reshape(-1), config.timeout_penalty, 0.0)
    return config.scale * r
