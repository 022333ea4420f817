"""LayoutVecEnv: :class:`~nogo.rl.vec_env.NoGoVecEnv` where every episode is played on a new random layout
(:mod:`nogo.layouts`), for the any-layout agent. Each environment keeps its own layout for its episode; the step,
the reward and the observation are the same functions as on one scenario, called per environment."""

from __future__ import annotations

import numpy as np

from nogo.envs.reward import RewardConfig, step_reward
from nogo.layouts import LayoutDistribution, training_rng
from nogo.rl.observation import observe
from nogo.rl.vec_env import RETRY_POOL, NoGoVecEnv
from nogo.scenario import Scenario
from nogo.vehicles.step import StepVehicle, sample_headings, sample_starts, step_vehicle


class LayoutVecEnv(NoGoVecEnv):
    """``n_envs`` episodes, each on a layout drawn from ``layouts`` when it starts
    (:func:`nogo.layouts.training_rng` of ``seed``), from a start drawn in it (``near_zones`` of them in the
    ring round a zone) headed at the goal; ``retry_failures`` of them start again where a recent episode
    failed, on its layout. ``scenario`` gives every layout its bounds and dynamics (speed, step, turn limit,
    goal radius)."""

    def __init__(self, scenario: Scenario, reward: RewardConfig, n_envs: int = 8, max_steps: int | None = None,
                 seed: int = 0, near_zones: float = 0.0, observation: str = "nearest",
                 layouts: LayoutDistribution | None = None, retry_failures: float = 0.0):
        self.layouts = layouts or LayoutDistribution()
        self.layout_rng = training_rng(seed)
        self.scenarios: list[Scenario] = [scenario] * n_envs
        self.vehicles: list[StepVehicle] = [step_vehicle(scenario)] * n_envs
        self.episodes = 0
        self.failed: list[tuple[Scenario, np.ndarray]] = []  # (layout, start pose) of recent failed episodes
        super().__init__(scenario, reward, n_envs, random_start=True, max_steps=max_steps, seed=seed,
                         near_zones=near_zones, observation=observation, retry_failures=retry_failures)

    def step_wait(self):
        events = np.empty(self.num_envs, dtype=int)
        reward = np.empty(self.num_envs, dtype=np.float32)
        for i, (s, vehicle) in enumerate(zip(self.scenarios, self.vehicles, strict=True)):
            o = vehicle.step(self.pos[i:i + 1], self.phi[i:i + 1], self._actions[i:i + 1])
            self.pos[i], self.phi[i], events[i] = o.positions[0], o.headings[0], o.events[0]
            self.steps[i] += 1
            ran_out = events[i] < 0 and self.steps[i] >= self.max_steps
            reward[i] = step_reward(self.reward, s, o.positions, o.actions, o.events, np.array([ran_out]))[0]
        terminated = events >= 0
        truncated = ~terminated & (self.steps >= self.max_steps)
        self.returns += reward
        done = terminated | truncated
        obs = self._obs()
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(done)
        if self.retry_failures > 0:
            self.failed += [(self.scenarios[i], self.start_pose[i].copy()) for i in ended if events[i] != 2]
            del self.failed[:-RETRY_POOL]
        for i in ended:
            infos[i] = {"terminal_observation": obs[i].copy(), "TimeLimit.truncated": bool(truncated[i]),
                        "is_success": bool(events[i] == 2), "layout": self.scenarios[i].name,
                        "episode": {"r": float(self.returns[i]), "l": int(self.steps[i]), "t": 0.0}}
        if len(ended):
            self._restart(ended)
            obs = self._obs()
        return obs, reward, done, infos

    def _restart(self, idx: np.ndarray) -> None:
        for i in idx:
            if self.failed and self.rng.uniform() < self.retry_failures:
                s, pose = self.failed[int(self.rng.integers(len(self.failed)))]
            else:
                s = self.layouts.draw(self.layout_rng, f"training-{self.episodes}", like=self.scenario)
                start = sample_starts(s, self.rng, 1, self.near_zones)
                pose = np.array([*start[0], sample_headings(s, self.rng, start)[0]])
            self.episodes += 1
            self.scenarios[i], self.vehicles[i] = s, step_vehicle(s)
            self.pos[i], self.phi[i] = pose[:2], pose[2]
            self.start_pose[i] = pose
            self.steps[i] = 0
            self.returns[i] = 0.0

    def _obs(self) -> np.ndarray:
        return np.concatenate([observe(s, self.pos[i:i + 1], self.phi[i:i + 1], self.observation)
                               for i, s in enumerate(self.scenarios)])
