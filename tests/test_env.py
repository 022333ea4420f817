import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import nogo.envs  # noqa: F401  (registers nogo/NoGo-v0)
from nogo.envs import NoGoEnv, RewardConfig, step_reward
from nogo.errors import NogoError, ScenarioError
from nogo.scenario import Scenario


def test_check_env_passes_in_both_start_modes():
    check_env(gym.make("nogo/NoGo-v0").unwrapped, skip_render_check=True)
    check_env(NoGoEnv(random_start=True), skip_render_check=True)


def test_registered_id_makes_the_env():
    env = gym.make("nogo/NoGo-v0", random_start=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_dynamics_are_the_papers_equations_on_random_actions(paper):
    rng = np.random.default_rng(0)
    for trial in range(20):
        env = NoGoEnv()
        obs, _ = env.reset(seed=trial)
        x, y, phi = 400.0, 400.0, math.atan2(-800.0, -600.0)
        assert np.allclose(obs, [x, y, phi])
        for _ in range(paper.max_steps):
            a = rng.uniform(-paper.max_turn, paper.max_turn)
            obs, _, terminated, truncated, _ = env.step(np.array([a]))
            phi = phi + a                                     # eq. (6)
            x, y = x + 0.25 * 200 * math.cos(phi), y + 0.25 * 200 * math.sin(phi)  # eq. (7)
            assert obs[0] == pytest.approx(x, abs=1e-9) and obs[1] == pytest.approx(y, abs=1e-9)
            assert math.cos(obs[2]) == pytest.approx(math.cos(phi)) and math.sin(obs[2]) == pytest.approx(math.sin(phi))
            assert -math.pi <= obs[2] < math.pi
            if terminated or truncated:
                break


def test_actions_beyond_the_bound_are_clipped(paper):
    env = NoGoEnv()
    env.reset()
    _, _, _, _, info = env.step(np.array([10.0]))
    assert info["action"] == paper.max_turn


def test_reward_equals_eq8_by_hand(paper):
    env = NoGoEnv()
    env.reset(options={"start": (-200.0, 500.0), "heading": 0.0})
    a = 0.1
    _, r, _, _, _ = env.step(np.array([a]))
    x, y = -200.0 + 50 * math.cos(a), 500.0 + 50 * math.sin(a)
    inv = np.linalg.inv([[40000.0, 100.0], [100.0, 40000.0]])
    dg, do = np.array([x + 200.0, y + 400.0]), np.array([x, y])
    expected = (3000 * math.exp(-0.5 * dg @ inv @ dg) - 500 * math.exp(-0.5 * do @ inv @ do)
                - 1.5 * math.degrees(a) ** 2)
    assert r == pytest.approx(expected, rel=1e-12)


def test_reward_at_given_points(paper):
    cfg = RewardConfig()
    pts = np.array([[-200.0, -400.0], [0.0, 0.0], [100.0, -50.0]])
    got = step_reward(cfg, paper, pts, [0.0, 0.2, -0.3])
    # at the goal: w1 * 1 - w2 * N(goal, O); at the centre: w1 * N(O, goal) - w2 * 1 - w3 * (0.2 rad in deg)^2
    s = 1 / (40000.0**2 - 100.0**2)

    def q(dx, dy):  # d^T Sigma^-1 d
        return s * (40000 * dx * dx - 200 * dx * dy + 40000 * dy * dy)

    assert got[0] == pytest.approx(3000 - 500 * math.exp(-0.5 * q(-200, -400)))
    assert got[1] == pytest.approx(3000 * math.exp(-0.5 * q(200, 400)) - 500 - 1.5 * math.degrees(0.2) ** 2)
    assert got[2] == pytest.approx(3000 * math.exp(-0.5 * q(300, 350)) - 500 * math.exp(-0.5 * q(100, -50))
                                   - 1.5 * math.degrees(0.3) ** 2)
    radians = step_reward(RewardConfig(action_unit="rad"), paper, pts[1:2], [0.2])
    assert radians[0] == pytest.approx(3000 * math.exp(-0.5 * q(200, 400)) - 500 - 1.5 * 0.04)


def test_terminal_terms_and_scale(paper):
    cfg = RewardConfig(goal_bonus=100.0, failure_penalty=40.0, scale=0.5)
    base = step_reward(RewardConfig(), paper, [[300.0, 300.0]] * 4, [0.0] * 4)
    got = step_reward(cfg, paper, [[300.0, 300.0]] * 4, [0.0] * 4, np.array([-1, 0, 1, 2]))
    assert got == pytest.approx(0.5 * (base + np.array([0.0, -40.0, -40.0, 100.0])))


def test_episode_ends_on_entering_the_zone_between_samples():
    env = NoGoEnv()
    # heading east along y = 239.5: both endpoints lie outside the zone (|p| = 240.8), the chord inside
    env.reset(options={"start": (-25.0, 260.0), "heading": 0.0})
    assert not env.step(np.array([0.0]))[2]
    env.reset(options={"start": (-25.0, 239.5), "heading": 0.0})
    _, _, terminated, _, info = env.step(np.array([0.0]))
    assert np.linalg.norm(info["position"]) > 240 and np.linalg.norm([-25.0, 239.5]) > 240
    assert terminated and info["event"] == "entered_zone"


def test_episode_ends_on_reaching_and_leaving_bounds():
    env = NoGoEnv()
    env.reset(options={"start": (-200.0, -300.0)})  # heading points at the goal, 100 away
    _, _, terminated, _, info = env.step(np.array([0.0]))
    assert terminated and info["event"] == "reached"
    env.reset(options={"start": (580.0, 0.0), "heading": 0.0})
    _, _, terminated, _, info = env.step(np.array([0.0]))
    assert terminated and info["event"] == "out_of_bounds"


def test_truncation_after_max_steps():
    env = NoGoEnv(Scenario(max_steps=3))
    env.reset(options={"start": (500.0, 500.0), "heading": math.pi / 2})
    flags = [env.step(np.array([0.5]))[2:4] for _ in range(3)]
    assert flags[-1] == (False, True) and flags[0] == (False, False)


def test_heading_defaults_to_the_goal_or_the_scenarios():
    env = NoGoEnv(Scenario(start_heading=1.0))
    assert env.reset()[0][2] == pytest.approx(1.0)
    obs, _ = NoGoEnv().reset(options={"start": (-200.0, 500.0)})
    assert obs[2] == pytest.approx(-math.pi / 2)


def test_seeding_gives_identical_episodes():
    def episode(seed):
        env = NoGoEnv(random_start=True)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(10):
            obs, r, te, tr, _ = env.step(env.action_space.sample())
            out.append(np.append(obs, r))
            if te or tr:
                break
        return out

    a, b, c = episode(5), episode(5), episode(6)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=False)) and len(a) == len(b)
    assert not np.array_equal(a[0], c[0])


def test_random_starts_are_free_and_in_bounds(paper):
    env = NoGoEnv(random_start=True)
    env.reset(seed=0)
    starts = np.array([env.reset()[0][:2] for _ in range(300)])
    assert (np.linalg.norm(starts, axis=1) > 240).all()
    assert (np.abs(starts) <= 600).all()
    assert (np.linalg.norm(starts - paper.goal, axis=1) > paper.goal_radius).all()


def test_bad_reset_start_is_a_clear_error():
    env = NoGoEnv()
    with pytest.raises(ScenarioError, match="start"):
        env.reset(options={"start": (0.0, 0.0)})
    with pytest.raises(ScenarioError, match="start"):
        env.reset(options={"start": "here"})


def test_the_env_takes_a_scenario_by_name_or_table_and_refuses_the_rest():
    assert gym.make("nogo/NoGo-v0", scenario="paper").unwrapped.scenario == Scenario()
    table = {"start": [100.0, 500.0]}
    assert gym.make("nogo/NoGo-v0", scenario=table).unwrapped.scenario.start == (100.0, 500.0)
    for kwargs, words in ((dict(scenario=3), "scenario must be"), (dict(random_start="yes"), "random_start"),
                          (dict(reward="x"), "reward must be"), (dict(scenario="moon"), "no built-in")):
        with pytest.raises(NogoError, match=words):
            NoGoEnv(**kwargs)


def test_the_env_follows_gymnasiums_conventions():
    env = NoGoEnv()
    with pytest.raises(NogoError, match="reset"):
        env.step(np.array([0.0]))  # no reset yet
    env.reset()
    for bad in (np.array([math.nan]), np.array([math.inf]), np.array([0.1, 0.2])):
        with pytest.raises(NogoError, match="finite number"):
            env.step(bad)
    with pytest.raises(NogoError, match="heading"):
        env.reset(options={"heading": math.nan})
    with pytest.raises(NogoError, match="unknown reset option"):
        env.reset(options={"strat": (1, 2)})
    env.reset(options={"start": (300.0, 0.0), "heading": math.pi})  # straight into the zone
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(np.array([0.0]))
        done = term or trunc
    with pytest.raises(NogoError, match="call reset"):
        env.step(np.array([0.0]))
    env.reset()
    env.step(np.array([0.0]))


def test_the_docs_state_the_action_penalty_unit_the_env_uses():
    from pathlib import Path
    readme = (Path(__file__).parents[1] / "docs" / "judge.md").read_text()
    assert RewardConfig().action_unit == "deg"
    assert "the action penalty w3 |A|² takes A in degrees" in readme and "position, A in radians" not in readme


def test_the_registered_ids_make_checked_envs_with_their_episode_limits():
    import warnings
    pytest.importorskip("numba")
    for env_id, kwargs, shape, limit in (("nogo/NoGo-v0", {}, (3,), 24),
                                         ("nogo/NoGoObserved-v0", {"observation": "zones"}, (9,), 24),
                                         ("nogo/NoGoObserved-v0", {"scenario": "three_zones", "observation": "bounds"},
                                          (27,), 24),
                                         ("nogo/RandomLayout-v0", {}, (40,), 80)):
        env = gym.make(env_id, **kwargs)
        assert env.observation_space.shape == shape and env.spec.max_episode_steps == limit
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        with warnings.catch_warnings():  # the checker's note that a wrapper (the observation) is checked
            warnings.simplefilter("ignore")
            check_env(env.unwrapped if env_id == "nogo/NoGo-v0" else env.env, skip_render_check=True)


def test_the_random_layout_env_draws_a_layout_each_episode_as_its_seed_says():
    pytest.importorskip("numba")
    env = gym.make("nogo/RandomLayout-v0")
    env.reset(seed=4)
    first = env.unwrapped.scenario
    env.reset()
    second = env.unwrapped.scenario
    assert first.zones != second.zones and 1 <= len(first.zones) <= 5
    again = gym.make("nogo/RandomLayout-v0")
    again.reset(seed=4)
    assert again.unwrapped.scenario.zones == first.zones
    with pytest.raises(NogoError, match="on random layouts use 'nearest'"):
        gym.make("nogo/RandomLayout-v0", observation="zones")


def test_an_rgb_frame_shows_the_zones_the_goal_and_the_path():
    from nogo.envs.render import GOAL, PATH, VEHICLE, ZONE
    env = NoGoEnv(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([0.0]))
    img = env.render()
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8
    assert (img[128, 128] == ZONE).all()  # the paper's zone round the origin, the frame's centre
    colours = {tuple(c) for c in img.reshape(-1, 3)}
    assert {GOAL, PATH, VEHICLE} <= colours
    assert NoGoEnv().render() is None
    with pytest.raises(NogoError, match="render_mode"):
        NoGoEnv(render_mode="human")


def test_a_library_trains_on_the_random_layouts_through_gym_make_alone():
    """A few hundred steps of SB3's PPO (not the DDPG nogo trains) on the registered random-layout env."""
    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make("nogo/RandomLayout-v0")
    model = sb3.PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0, device="cpu", verbose=0)
    model.learn(256)
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action.astype(env.action_space.dtype)) and model.num_timesteps >= 256
