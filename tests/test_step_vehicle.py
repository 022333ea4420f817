"""The one step rule: the env, the vec env, agent rollouts and pursuit all drive the same vehicle."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nogo.envs import NoGoEnv, RewardConfig
from nogo.geometry import wrap_angle
from nogo.planners import plan_many
from nogo.result import EVENTS
from nogo.scenario import Scenario, Zone
from nogo.vehicles.step import advance, sample_starts, scale_observation, step_vehicle

SCENARIOS = [Scenario(), Scenario(start=(500.0, 450.0), goal=(-450.0, -400.0),
                                  zones=(Zone((0.0, 0.0), 180.0), Zone((-300.0, -150.0), 90.0)))]


def env_episode(s, start, heading, actions):
    env = NoGoEnv(s)
    obs, _ = env.reset(options={"start": tuple(start), "heading": heading})
    pts, event = [obs[:2]], "timeout"
    for a in actions:
        obs, _, term, _trunc, info = env.step(np.array([a]))
        pts.append(obs[:2])
        if term:
            event = info["event"]
            break
    return np.array(pts), event


def traj_heading(heading, traj) -> np.ndarray:
    """The heading after the last step of a one-episode drive (eq. 6, wrapped each step as the vehicle does)."""
    phi = wrap_angle(np.array([heading]))
    for a in traj.actions[0, :int(traj.n_steps[0])]:
        phi = wrap_angle(phi + a)
    return phi


def scripted(actions):
    """A controller replaying ``actions`` (one episode)."""
    return lambda pos, phi, k: np.full(len(pos), actions[k])


states = st.tuples(st.integers(0, 1), st.floats(-550, 550), st.floats(-550, 550), st.floats(-math.pi, math.pi),
                   st.lists(st.floats(-0.7, 0.7), min_size=1, max_size=24))


@settings(max_examples=60, deadline=None)
@given(states)
def test_env_vec_env_and_drive_give_the_same_trajectory_and_first_event(state):
    which, x, y, heading, actions = state
    s = SCENARIOS[which]
    if any(math.hypot(x - z.center[0], y - z.center[1]) <= z.radius for z in s.zones):
        return
    s = s.with_start(x, y) if (x, y) != s.goal else s
    pts, event = env_episode(s, (x, y), heading, actions)
    traj = step_vehicle(s).drive(scripted(actions), [(x, y)], [heading], len(actions))
    k = int(traj.n_steps[0])
    assert np.array_equal(traj.positions[0, :k + 1], pts)
    assert (EVENTS[traj.events[0]] if traj.events[0] >= 0 else "timeout") == event
    pytest.importorskip("stable_baselines3")
    from nogo.rl.vec_env import NoGoVecEnv
    venv = NoGoVecEnv(s, RewardConfig(), n_envs=1, max_steps=len(actions))
    venv.reset()
    venv.pos[:], venv.phi[:] = (x, y), wrap_angle(heading)  # as reset(options=...) and drive() wrap it
    for i, a in enumerate(actions):
        before = venv.pos.copy()
        _, _, done, infos = venv.step(np.array([[a]]))
        if done[0]:
            assert i + 1 == k and bool(infos[0]["is_success"]) == (event == "reached")
            expected = scale_observation(s, pts[-1:], traj_heading(heading, traj))
            assert np.array_equal(infos[0]["terminal_observation"], expected[0])
            break
        assert np.array_equal(venv.pos[0], pts[i + 1]), (before, i)
    else:
        assert event == "timeout" and k == len(actions)


def test_pursuit_paths_replay_in_the_env():
    s = Scenario()
    starts = np.array([(400.0, 400.0), (-500.0, 300.0), (260.0, 100.0), (100.0, -450.0)])
    for start, p in zip(starts, plan_many(s, starts, "pursuit", steps=48), strict=False):
        pts, event = env_episode(s, start, None, p.details["actions"])
        assert np.array_equal(pts, p.points) and event == p.reason


def test_advance_is_the_papers_equations():
    pos, phi = advance(np.array([[1.0, 2.0]]), np.array([0.3]), np.array([0.1]), 50.0)
    assert pos[0] == pytest.approx([1 + 50 * math.cos(0.4), 2 + 50 * math.sin(0.4)])
    assert phi[0] == pytest.approx(0.4)


def test_one_start_sampler_for_env_and_training():
    s = Scenario()
    env = NoGoEnv(s, random_start=True)
    obs, _ = env.reset(seed=3)
    assert np.array_equal(obs[:2], sample_starts(s, np.random.default_rng(3), 1)[0])
    starts = np.array([env.sample_start() for _ in range(200)])
    assert (np.linalg.norm(starts, axis=1) > 240).all() and (np.abs(starts) <= 600).all()
