"""NoGoVecEnv: n copies of :class:`nogo.envs.NoGoEnv` stepped together in numpy, as an SB3 ``VecEnv``.

It steps with the same :meth:`nogo.vehicles.step.StepVehicle.step` and rewards with the same ``step_reward`` as
NoGoEnv, so both give the same episodes; only the observation the network sees is the
config's layout (:mod:`nogo.rl.observation`) instead of the raw state.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from nogo.envs.reward import RewardConfig, step_reward
from nogo.rl.observation import check_observation, n_observations, observe
from nogo.scenario import Scenario
from nogo.vehicles.step import sample_headings, sample_starts, step_vehicle

RETRY_POOL = 2000
"""Start poses of recent failed episodes kept for ``retry_failures``."""


class NoGoVecEnv(VecEnv):
    """``n_envs`` NoGo episodes at once; fixed start (specialised agent) or random starts (general agent, with
    ``near_zones`` of them in a ring round the zones, ``random_headings`` of them headed anywhere,
    ``auto_headings`` of them along the exact path's first leg and
    ``retry_failures`` of them started again where a recent episode failed)."""

    def __init__(self, scenario: Scenario, reward: RewardConfig, n_envs: int = 8, random_start: bool = False,
                 max_steps: int | None = None, seed: int = 0, near_zones: float = 0.0,
                 random_headings: float = 0.0, retry_failures: float = 0.0, observation: str = "state",
                 auto_headings: float = 0.0):
        self.scenario, self.reward = scenario, reward
        self.random_start = random_start
        self.near_zones = near_zones
        self.random_headings = random_headings
        self.auto_headings = auto_headings
        self.retry_failures = retry_failures
        self.observation = check_observation(observation)
        self.failures = np.zeros((RETRY_POOL, 3))  # (x, y, phi) of the starts of recent failed episodes
        self.n_failures = 0
        self.max_steps = max_steps or scenario.max_steps
        self.rng = np.random.default_rng(seed)
        self.vehicle = step_vehicle(scenario)
        self.render_mode = None
        obs_space = spaces.Box(-4.0, 4.0, shape=(n_observations(scenario, observation),), dtype=np.float32)
        act_space = spaces.Box(-scenario.max_turn, scenario.max_turn, shape=(1,), dtype=np.float32)
        super().__init__(n_envs, obs_space, act_space)
        self.pos = np.zeros((n_envs, 2))
        self.phi = np.zeros(n_envs)
        self.start_pose = np.zeros((n_envs, 3))
        self.steps = np.zeros(n_envs, dtype=int)
        self.returns = np.zeros(n_envs)
        self._actions = np.zeros(n_envs)

    # ---- the VecEnv protocol ----------------------------------------------------------------------------
    def reset(self):
        self._restart(np.arange(self.num_envs))
        return self._obs()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=float).reshape(self.num_envs)

    def step_wait(self):
        o = self.vehicle.step(self.pos, self.phi, self._actions)
        code = o.events
        self.pos, self.phi = o.positions, o.headings
        self.steps += 1
        terminated = code >= 0
        truncated = ~terminated & (self.steps >= self.max_steps)
        reward = step_reward(self.reward, self.scenario, o.positions, o.actions, code, truncated).astype(np.float32)
        self.returns += reward
        done = terminated | truncated
        obs = self._obs()
        infos = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(done)
        if self.retry_failures > 0:
            self._remember(self.start_pose[ended[code[ended] != 2]])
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
        phi = sample_headings(self.scenario, self.rng, starts, self.random_headings, self.auto_headings)
        if self.retry_failures > 0 and self.random_start and self.n_failures:
            again = np.flatnonzero(self.rng.uniform(size=len(idx)) < self.retry_failures)
            pick = self.failures[self.rng.integers(min(self.n_failures, RETRY_POOL), size=len(again))]
            starts[again], phi[again] = pick[:, :2], pick[:, 2]
        self.pos[idx] = starts
        self.phi[idx] = phi
        self.start_pose[idx] = np.column_stack([starts, phi])
        self.steps[idx] = 0
        self.returns[idx] = 0.0

    def _remember(self, poses: np.ndarray) -> None:
        """Keep the start poses of failed episodes, the newest RETRY_POOL of them."""
        poses = poses[-RETRY_POOL:]
        self.failures[(self.n_failures + np.arange(len(poses))) % RETRY_POOL] = poses
        self.n_failures += len(poses)

    def _obs(self) -> np.ndarray:
        return observe(self.scenario, self.pos, self.phi, self.observation)
