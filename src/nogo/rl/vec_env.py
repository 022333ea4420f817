"""NoGoVecEnv: n copies of :class:`nogo.envs.NoGoEnv` stepped together in numpy, as an SB3 ``VecEnv``.

It calls the same functions as NoGoEnv (``advance``, ``segment_events``, ``step_reward``), so both give the
same episodes; only the observation the network sees is scaled (:func:`scale_observation`).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from nogo.envs.nogo_env import advance, initial_headings
from nogo.envs.reward import RewardConfig, step_reward
from nogo.plan import first_events, segment_events
from nogo.scenario import Scenario

OBSERVATION_LAYOUT = "[(x - x_mid) / x_half, (y - y_mid) / y_half, phi / pi]"
"""What the network sees: the paper's state [x, y, phi], scaled by the bounds' centre and half-widths."""


def scale_observation(scenario: Scenario, positions: np.ndarray, headings: np.ndarray) -> np.ndarray:
    """The network's input for states [x, y, phi]: see :data:`OBSERVATION_LAYOUT`; shape (N, 3), float32."""
    (x0, x1), (y0, y1) = scenario.bounds
    pos = np.asarray(positions, dtype=float)
    out = np.empty((len(pos), 3), dtype=np.float32)
    out[:, 0] = (pos[:, 0] - (x0 + x1) / 2) / ((x1 - x0) / 2)
    out[:, 1] = (pos[:, 1] - (y0 + y1) / 2) / ((y1 - y0) / 2)
    out[:, 2] = np.asarray(headings, dtype=float) / math.pi
    return out


def sample_starts(scenario: Scenario, rng: np.random.Generator, n: int, near_zones: float = 0.0) -> np.ndarray:
    """n starts uniform in the bounds, outside every zone (and its edge) and outside the goal's neighbourhood;
    with ``near_zones`` > 0 that share of them is drawn instead from a ring three step lengths wide around a
    random zone, where starting headed into the zone is hardest."""
    (x0, x1), (y0, y1) = scenario.bounds
    centers = np.array([z.center for z in scenario.zones])
    radii = np.array([z.radius for z in scenario.zones])
    out = np.empty((0, 2))
    for _ in range(1000):
        p = np.column_stack([rng.uniform(x0, x1, 2 * n), rng.uniform(y0, y1, 2 * n)])
        if near_zones > 0:
            k = rng.integers(len(radii), size=2 * n)
            ang = rng.uniform(-np.pi, np.pi, 2 * n)
            dist = radii[k] + rng.uniform(0.0, 3 * scenario.step_length, 2 * n)
            ring = centers[k] + dist[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
            p = np.where((rng.uniform(size=2 * n) < near_zones)[:, None], ring, p)
            p = p[(p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)]
        free = (np.linalg.norm(p[:, None] - centers[None], axis=-1) > radii).all(axis=1)
        free &= np.linalg.norm(p - np.asarray(scenario.goal), axis=1) > scenario.goal_radius
        out = np.vstack([out, p[free]])
        if len(out) >= n:
            return out[:n]
    from nogo.errors import ScenarioError
    raise ScenarioError("zones", "no free start found in the bounds: the zones cover them")


class NoGoVecEnv(VecEnv):
    """``n_envs`` NoGo episodes at once; fixed start (specialised agent) or random starts (general agent)."""

    def __init__(self, scenario: Scenario, reward: RewardConfig, n_envs: int = 8, random_start: bool = False,
                 max_steps: int | None = None, seed: int = 0, near_zones: float = 0.0):
        self.scenario, self.reward = scenario, reward
        self.random_start = random_start
        self.near_zones = near_zones
        self.max_steps = max_steps or scenario.max_steps
        self.rng = np.random.default_rng(seed)
        self.render_mode = None
        obs_space = spaces.Box(-2.0, 2.0, shape=(3,), dtype=np.float32)
        act_space = spaces.Box(-scenario.max_turn, scenario.max_turn, shape=(1,), dtype=np.float32)
        super().__init__(n_envs, obs_space, act_space)
        self.pos = np.zeros((n_envs, 2))
        self.phi = np.zeros(n_envs)
        self.steps = np.zeros(n_envs, dtype=int)
        self.returns = np.zeros(n_envs)
        self._actions = np.zeros(n_envs)

    # ---- the VecEnv protocol ----------------------------------------------------------------------------
    def reset(self):
        self._restart(np.arange(self.num_envs))
        return self._obs()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.clip(np.asarray(actions, dtype=float).reshape(self.num_envs), -self.scenario.max_turn,
                                self.scenario.max_turn)

    def step_wait(self):
        a = self._actions
        p1, phi1 = advance(self.pos, self.phi, a, self.scenario.step_length)
        code, _ = first_events(segment_events(self.scenario, self.pos, p1))
        self.pos, self.phi = p1, phi1
        self.steps += 1
        terminated = code >= 0
        truncated = ~terminated & (self.steps >= self.max_steps)
        reward = step_reward(self.reward, self.scenario, p1, a, code, truncated).astype(np.float32)
        self.returns += reward
        done = terminated | truncated
        obs = self._obs()
        infos = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(done)
        for i in ended:
            infos[i] = {"terminal_observation": obs[i].copy(), "TimeLimit.truncated": bool(truncated[i]),
                        "is_success": bool(code[i] == 2),
                        "episode": {"r": float(self.returns[i]), "l": int(self.steps[i]), "t": 0.0}}
        if len(ended):
            self._restart(ended)
            obs = self._obs()
        return obs, reward, done, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name, indices=None):
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        return [getattr(self, method_name)(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]

    def seed(self, seed: int | None = None):
        self.rng = np.random.default_rng(seed)
        return [seed] * self.num_envs

    # ---- helpers ----------------------------------------------------------------------------------------
    def _restart(self, idx: np.ndarray) -> None:
        if self.random_start:
            starts = sample_starts(self.scenario, self.rng, len(idx), self.near_zones)
        else:
            starts = np.tile(np.asarray(self.scenario.start, dtype=float), (len(idx), 1))
        self.pos[idx] = starts
        self.phi[idx] = initial_headings(self.scenario, starts)
        self.steps[idx] = 0
        self.returns[idx] = 0.0

    def _obs(self) -> np.ndarray:
        return scale_observation(self.scenario, self.pos, self.phi)
