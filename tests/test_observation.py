"""The observation layouts of nogo.rl.observation: the ``zones`` and ``bounds`` values against a hand
computation (bearings by atan2, an independent formula), the same numbers in the vec env, the compiled closed
loop and the vehicle driving the policy (bit for bit), and the errors."""

import math

import numpy as np
import pytest

from nogo.errors import NogoError
from nogo.rl.config import TrainConfig
from nogo.rl.observation import n_observations, observe
from nogo.rl.policy import NumpyPolicy
from nogo.rl.records import config_from_dict
from nogo.scenario import Scenario, builtin_scenario
from nogo.vehicles.step import sample_starts, scale_observation, step_vehicle


def by_hand(s: Scenario, p, phi, name: str = "zones"):
    """The zones (or bounds) layout at one state, written out with angles."""
    (x0, x1), (y0, y1) = s.bounds
    scale = max(x1 - x0, y1 - y0) / 2
    g = np.subtract(s.goal, p)
    bg = math.atan2(g[1], g[0]) - phi
    row = [*scale_observation(s, np.array([p]), np.array([phi]))[0], np.hypot(*g) / scale, math.cos(bg), math.sin(bg)]
    for z in s.zones:
        v = np.subtract(z.center, p)
        b = math.atan2(v[1], v[0]) - phi
        row += [s.step_length / (s.step_length + max(np.hypot(*v) - z.radius, 0.0)), math.cos(b), math.sin(b)]
    if name == "bounds":  # east, north, west, south: the distance to the side, the bearing of the way out
        for gap, out in ((x1 - p[0], 0.0), (y1 - p[1], math.pi / 2), (p[0] - x0, math.pi), (p[1] - y0, -math.pi / 2)):
            row += [s.step_length / (s.step_length + max(gap, 0.0)), math.cos(out - phi), math.sin(out - phi)]
    return np.array(row)


@pytest.mark.parametrize("name", ["paper", "three_zones"])
@pytest.mark.parametrize("layout, extra", [("zones", 0), ("bounds", 12)])
def test_zones_and_bounds_layouts_against_a_hand_computation(name, layout, extra):
    s = builtin_scenario(name)
    rng = np.random.default_rng(0)
    pos = sample_starts(s, rng, 50)
    phi = rng.uniform(-math.pi, math.pi, 50)
    obs = observe(s, pos, phi, layout)
    n = 6 + 3 * len(s.zones) + extra
    assert obs.shape == (50, n) == (50, n_observations(s, layout)) and obs.dtype == np.float32
    for i in range(50):
        assert obs[i] == pytest.approx(by_hand(s, pos[i], phi[i], layout), abs=2e-7)
    assert np.array_equal(obs[:, :3], observe(s, pos, phi, "state"))
    assert np.array_equal(obs[:, :6 + 3 * len(s.zones)], observe(s, pos, phi, "zones"))


def test_zones_layout_at_known_states():
    s = Scenario()  # one zone of radius 240 at the origin, step length 50
    # one step from the edge, due east, headed at the centre: nearness 1/2, bearing 0
    o = observe(s, np.array([[290.0, 0.0]]), np.array([math.pi]), "zones")[0]
    assert o[6:9] == pytest.approx([0.5, 1.0, 0.0])
    # on the edge, headed north: the centre lies to the left (bearing +90 degrees), nearness 1
    o = observe(s, np.array([[0.0, -240.0]]), np.array([0.0]), "zones")[0]
    assert o[6:9] == pytest.approx([1.0, 0.0, 1.0], abs=1e-7)
    # at the goal itself the bearing is taken as straight ahead
    o = observe(s, np.array([s.goal]), np.array([1.0]), "zones")[0]
    assert o[3:6] == pytest.approx([0.0, 1.0, 0.0])


def test_bounds_layout_at_known_states():
    s = Scenario()  # bounds [-600, 600]^2, step length 50
    # one step from the east side headed out of it: nearness 1/2 and the way out straight ahead
    o = observe(s, np.array([[550.0, 0.0]]), np.array([0.0]), "bounds")[0]
    assert o[9:21] == pytest.approx([0.5, 1.0, 0.0, 50 / 650, 0.0, 1.0, 50 / 1200, -1.0, 0.0, 50 / 650, 0.0, -1.0],
                                    abs=1e-7)
    # on the north side (and beyond it, floored), headed west: the way out lies to the right
    for y in (600.0, 640.0):
        o = observe(s, np.array([[0.0, y]]), np.array([math.pi]), "bounds")[0]
        assert o[12:15] == pytest.approx([1.0, 0.0, -1.0], abs=1e-7)


def random_policy(n_inputs: int, seed: int, observation: str) -> NumpyPolicy:
    rng = np.random.default_rng(seed)
    sizes = [n_inputs, 16, 16, 1]
    layers = tuple((rng.normal(0, 1.5, (o, i)), rng.normal(0, 0.3, o), act)
                   for i, o, act in zip(sizes, sizes[1:], ["ReLU", "ReLU", "Tanh"], strict=False))
    return NumpyPolicy(layers, -math.radians(30), math.radians(30), observation)


def nearest_by_hand(s: Scenario, p, phi):
    """The nearest layout at one state, written out with angles and a sort."""
    (x0, x1), (y0, y1) = s.bounds
    scale = max(x1 - x0, y1 - y0) / 2
    g = np.subtract(s.goal, p)
    bg = math.atan2(g[1], g[0]) - phi
    row = [np.hypot(*g) / scale, math.cos(bg), math.sin(bg)]
    gaps = [max(math.dist(z.center, p) - z.radius, 0.0) for z in s.zones]
    for j in sorted(range(len(s.zones)), key=lambda j: (gaps[j], j))[:5]:
        z = s.zones[j]
        b = math.atan2(z.center[1] - p[1], z.center[0] - p[0]) - phi
        row += [1.0, s.step_length / (s.step_length + gaps[j]), math.cos(b), math.sin(b), z.radius / scale]
    row += [0.0] * (5 * max(0, 5 - len(s.zones)))
    for gap, out in ((x1 - p[0], 0.0), (y1 - p[1], math.pi / 2), (p[0] - x0, math.pi), (p[1] - y0, -math.pi / 2)):
        row += [s.step_length / (s.step_length + max(gap, 0.0)), math.cos(out - phi), math.sin(out - phi)]
    return np.array(row)


@pytest.mark.parametrize("n_zones", [1, 3, 5, 8])
def test_the_nearest_layout_is_the_same_size_and_order_free_and_matches_a_hand_computation(n_zones):
    import dataclasses

    from nogo.layouts import random_layouts
    from nogo.scenario import Zone
    rng = np.random.default_rng(n_zones)
    base = random_layouts(1, seed=3)[0]
    zones = tuple(Zone((float(x), float(y)), float(r)) for x, y, r in zip(
        rng.uniform(-450, 450, n_zones), rng.uniform(-450, 450, n_zones), rng.uniform(30, 120, n_zones), strict=True))
    s = dataclasses.replace(base, zones=zones)
    pos = sample_starts(s, rng, 40)
    phi = rng.uniform(-math.pi, math.pi, 40)
    obs = observe(s, pos, phi, "nearest")
    assert obs.shape == (40, 40) == (40, n_observations(s, "nearest")) and obs.dtype == np.float32
    for i in range(40):
        assert obs[i] == pytest.approx(nearest_by_hand(s, pos[i], phi[i]), abs=2e-7)
    shuffled = dataclasses.replace(s, zones=tuple(zones[k] for k in rng.permutation(n_zones)))
    assert np.array_equal(observe(shuffled, pos, phi, "nearest"), obs)  # the zones as a set
    shift = np.array([137.0, -91.0])  # the whole layout moved: the same view (nothing of where it is)
    moved = dataclasses.replace(s, zones=tuple(Zone(tuple(np.add(z.center, shift)), z.radius) for z in zones),
                                goal=tuple(np.add(s.goal, shift)), start=tuple(np.add(s.start, shift)),
                                bounds=tuple((lo + d, hi + d) for (lo, hi), d in zip(s.bounds, shift, strict=True)))
    assert observe(moved, pos + shift, phi, "nearest") == pytest.approx(obs, abs=1e-6)


@pytest.mark.parametrize("name, layout", [("paper", "zones"), ("three_zones", "zones"), ("paper", "bounds"),
                                          ("three_zones", "nearest")])
def test_compiled_rollout_observing_zones_is_the_vehicle_driving_it_bit_for_bit(name, layout):
    from nogo.rl.rollout import compiled_rollout

    s = builtin_scenario(name)
    pol = random_policy(n_observations(s, layout), 1, layout)
    rng = np.random.default_rng(5)
    starts = sample_starts(s, rng, 200)
    headings = rng.uniform(-np.pi, np.pi, 200)
    a = compiled_rollout(pol, s, starts, headings, 48)
    b = step_vehicle(s).drive(lambda p, ph, k: pol(observe(s, p, ph, layout)), starts, headings, 48)
    assert np.array_equal(a.positions, b.positions, equal_nan=True) and np.array_equal(a.actions, b.actions)
    assert np.array_equal(a.events, b.events) and np.array_equal(a.event_t, b.event_t)
    assert len(set(a.events.tolist())) >= 2
    for i in range(0, 200, 41):
        one = compiled_rollout(pol, s, starts[i:i + 1], headings[i:i + 1], 48)
        assert np.array_equal(one.positions[0], a.positions[i], equal_nan=True)


def test_vec_env_observes_in_its_layout():
    pytest.importorskip("stable_baselines3")
    from nogo.rl.vec_env import NoGoVecEnv

    s = builtin_scenario("three_zones")
    venv = NoGoVecEnv(s, TrainConfig().training_reward, n_envs=4, random_start=True, observation="zones")
    obs = venv.reset()
    assert venv.observation_space.shape == (15,) and obs.shape == (4, 15)
    assert np.array_equal(obs, observe(s, venv.pos, venv.phi, "zones"))
    for _ in range(30):  # some episodes end and restart on the way
        obs, *_ = venv.step(np.full((4, 1), 0.5))
        assert np.array_equal(obs, observe(s, venv.pos, venv.phi, "zones"))


def test_bad_observation_and_mismatched_inputs():
    from nogo.rl.rollout import compiled_rollout

    with pytest.raises(NogoError, match="observation must be one of"):
        TrainConfig(observation="pixels")
    with pytest.raises(NogoError, match="observation must be one of"):
        observe(Scenario(), np.zeros((1, 2)), np.zeros(1), "pixels")
    old = {k: v for k, v in TrainConfig().__dict__.items() if k != "observation"}
    assert config_from_dict(old).observation == "state"  # agent files from before the field
    pol = random_policy(n_observations(builtin_scenario("three_zones"), "zones"), 0, "zones")
    with pytest.raises(NogoError, match=r"takes 15 inputs.*has 9"):
        compiled_rollout(pol, Scenario(), np.array([[400.0, 400.0]]), None, 24)


def test_an_agent_observing_the_nearest_zones_plans_on_a_layout_of_another_size(tmp_path):
    """Its networks take 40 inputs whatever the layout: trained on the paper's one zone, it rolls out (asked
    to, with force) on three zones and on eight."""
    pytest.importorskip("stable_baselines3")
    import nogo
    from nogo.layouts import random_layouts
    from nogo.rl.train import train
    agent = train(Scenario(), TrainConfig(observation="nearest", budget_steps=160, learning_starts=80,
                                          eval_every=160, buffer_size=500, batch_size=16), tmp_path / "a.zip")
    for other in (builtin_scenario("three_zones"), random_layouts(1, seed=8)[0]):
        with pytest.raises(NogoError, match="pass force=True"):
            nogo.plan(other, "ddpg", agent=agent)
        p = nogo.plan(other, "ddpg", agent=agent, force=True)
        assert p.details["steps"] >= 1 and p.reason in ("reached", "entered_zone", "out_of_bounds", "timeout")
