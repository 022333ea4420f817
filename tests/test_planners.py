"""Every planner against the exact one, on the same scenarios (rockit's pattern: one problem, every method)."""

import json
import re

import numpy as np
import pytest

import nogo
from conftest import BELOW_OPTIMUM
from nogo.planners import METHODS, exact_length, plan
from nogo.result import judge_path
from nogo.scenario import Scenario, Zone

SCENARIOS = {
    "paper": Scenario(),
    "west_start": Scenario().with_start(-500.0, 300.0),
    "two_zones": Scenario(start=(500.0, 450.0), goal=(-450.0, -400.0),
                          zones=(Zone((0.0, 0.0), 180.0), Zone((-300.0, -150.0), 90.0))),
}
TOLERANCE = {"exact": 1e-12, "ps": 5e-3}
"""Largest relative gap in travel time to the exact optimum each method may have."""


OPTIMISERS = [m for m in METHODS if METHODS[m].plans == "path" and "stable_baselines3" not in METHODS[m].requirements]
"""Complete paths of the free vehicle, held to the exact optimum here; rollouts of the step vehicle are held to
the exact optimum to the neighbourhood (pursuit below, agents in test_rl.py, and an agent's rollout refined by
PS there too)."""


def test_every_registered_planner_is_covered():
    assert set(OPTIMISERS) <= set(TOLERANCE)
    assert {m for m in METHODS if METHODS[m].plans == "rollout"} == {"ddpg", "td3", "sac", "pursuit", "step-optimum"}


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_pursuit_controller_is_held_to_the_exact_time_to_the_neighbourhood(name):
    from nogo.shortest.oracle import exact_length_to_neighbourhood
    s = SCENARIOS[name]
    p = plan(s, "pursuit", steps=2 * s.max_steps)  # the two-zone case needs 26 steps
    assert p.success and judge_path(s, p.points).success
    best = exact_length_to_neighbourhood(s) / s.speed
    assert best <= p.travel_time <= best * 1.1 + s.dt


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("method", OPTIMISERS)
def test_every_planner_reaches_the_goal_near_the_exact_optimum(method, name):
    if method == "ps":
        pytest.importorskip("casadi")
    s = SCENARIOS[name]
    p = plan(s, method)
    assert p.method == method and p.success and p.reason == "reached"
    best = exact_length(s) / s.speed
    assert -BELOW_OPTIMUM <= p.travel_time / best - 1 <= TOLERANCE[method]
    assert judge_path(s, p.points, stop_at_goal=False).success
    assert p.compute_seconds > 0 and len(p.times) == len(p.points)
    assert np.all(np.diff(p.times) >= 0)


@pytest.mark.parametrize("bad, words", [
    ({"start": [1, 2]}, "nogo.Scenario"), ("paper", "nogo.Scenario"), (None, "nogo.Scenario"),
])
def test_plan_refuses_what_is_not_a_scenario(bad, words):
    from nogo.errors import NogoError
    with pytest.raises(NogoError, match=words):
        plan(bad, "exact")


@pytest.mark.parametrize("starts", [[], [[1.0, 2.0, 3.0]], [["400", "400"]], [[np.nan, 0.0]], "here"])
def test_bad_starts_are_refused(starts):
    from nogo.errors import NogoError
    from nogo.planners import exact_lengths, plan_many
    with pytest.raises(NogoError, match="starts"):
        exact_lengths(Scenario(), starts)
    with pytest.raises(NogoError, match="starts"):
        plan_many(Scenario(), starts, "exact")


@pytest.mark.parametrize("method, options", [("pursuit", {"steps": -3}), ("pursuit", {"steps": 10**9}),
                                             ("ddpg", {"steps": -1, "agent": "x.zip"}),
                                             ("exact", {"arc_stepp": 0.1})])
def test_bad_planner_options_are_refused(method, options):
    from nogo.errors import NogoError
    if method == "ddpg":
        pytest.importorskip("stable_baselines3")
    with pytest.raises(NogoError, match=r"steps|arc_stepp"):
        plan(Scenario(), method, **options)


def test_a_far_small_zone_does_not_blow_up_the_ps_path():
    pytest.importorskip("casadi")
    s = Scenario(zones=(Zone((0.0, 0.0), 240.0), Zone((550.0, -550.0), 1e-3)))
    p = plan(s, "ps")
    assert p.success and len(p.points) < 500
    assert p.travel_time == pytest.approx(exact_length(s) / s.speed, rel=1e-3)


@pytest.mark.parametrize("method, options", [
    ("exact", {}), ("exact", {"vehicle": "turn-limited"}), ("exact", {"to": "neighbourhood"}), ("ps", {}),
    ("ps", {"vehicle": "turn-limited", "oracle": "none"}), ("pursuit", {}), ("step-optimum", {})])
def test_a_start_at_the_goal_is_the_trivial_plan_for_every_method(method, options):
    if method == "ps":
        pytest.importorskip("casadi")
    from nogo.reference import own_reference
    goal = Scenario().goal
    s = Scenario(start=goal)
    many = nogo.plan_many(Scenario(), [goal, (400.0, 400.0)], method, **options)
    assert many[1].success and not many[1].details.get("trivial")
    for p in (plan(s, method, **options), many[0]):
        assert p.success and p.reason == "reached" and p.length == 0.0 and p.travel_time == 0.0, p
        assert p.details["trivial"]
        if METHODS[method].stops_at_goal:
            assert p.details["steps"] == 0
    (own,) = own_reference(s, method, options)
    assert own.time == 0.0 and own.proven and (own.steps in (None, 0))
    if method == "step-optimum":
        assert p.details["class"] == "feasible" and p.details["steps_lower_bound"] == 0


def test_the_cli_plans_a_start_at_the_goal_as_the_trivial_plan(tmp_path):
    import subprocess
    import sys
    (tmp_path / "g.toml").write_text("start = [-200.0, -400.0]\n")
    for args in (["--method", "step-optimum", "--start", "-200", "-400"], ["--scenario", str(tmp_path / "g.toml")],
                 ["--scenario", str(tmp_path / "g.toml"), "--vehicle", "turn-limited"]):
        r = subprocess.run([sys.executable, "-m", "nogo", "plan", *args, "--json"], capture_output=True, text=True)
        assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
        out = json.loads(r.stdout)
        assert out["success"] and out["length"] == 0.0, args


def _many_zones(n):
    rng = np.random.default_rng(1)
    return Scenario(zones=tuple(Zone((float(x), float(y)), 2.0) for x, y in rng.uniform(-550, 450, (n, 2))),
                    start=(560.0, 560.0), goal=(-580.0, -580.0))


@pytest.mark.slow
def test_a_scenario_past_a_methods_zone_limit_is_refused_at_once_naming_one_that_takes_more(tmp_path):
    import time

    from nogo.errors import NogoError
    from nogo.maps.runner import MapSpec, run_map
    from nogo.planners.base import MAX_ZONES, PS_MAX_ZONES
    over_all, over_ps = _many_zones(MAX_ZONES + 1), _many_zones(PS_MAX_ZONES + 1)
    for name in METHODS:
        t0 = time.perf_counter()
        with pytest.raises(NogoError, match=f"zones: method {re.escape(name)} plans among at most .* the scenario has "
                                            f"{MAX_ZONES + 1}; no method plans among more than {MAX_ZONES}"):
            plan(over_all, name)
        assert time.perf_counter() - t0 < 5  # refused before any work (about a millisecond)
    for name in ("ps", "ddpg+ps"):
        with pytest.raises(NogoError, match=f"at most {PS_MAX_ZONES} zones .* use --method exact \\(up to"):
            nogo.plan_many(over_ps, [[500.0, 500.0]], name)
    with pytest.raises(NogoError, match="zones: method ps plans among at most"):
        run_map(over_ps, MapSpec("ps", spacing=200.0), tmp_path / "m")
    assert not (tmp_path / "m").exists()
    assert plan(over_ps, "exact").success  # under its own limit it plans
    if nogo.planners.base.available("stable_baselines3"):
        from nogo.rl.config import TrainConfig
        from nogo.rl.train import train
        with pytest.raises(NogoError, match="zones: training an agent takes at most 500 zones"):
            train(over_ps, TrainConfig(), tmp_path / "a.zip")
        assert not (tmp_path / "a.zip").exists()


def test_the_cli_refuses_too_many_zones_in_one_line(tmp_path):
    import subprocess
    import sys
    s = _many_zones(MAX := 1001)
    lines = [f"start = [{s.start[0]}, {s.start[1]}]", f"goal = [{s.goal[0]}, {s.goal[1]}]"]
    lines += [f"[[zones]]\ncenter = [{z.center[0]!r}, {z.center[1]!r}]\nradius = 2.0" for z in s.zones]
    (tmp_path / "z.toml").write_text("\n".join(lines) + "\n")
    for command in (["plan"], ["map", "--out", str(tmp_path / "m")]):
        r = subprocess.run([sys.executable, "-m", "nogo", *command, "--scenario", str(tmp_path / "z.toml")],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and f"has {MAX}" in r.stderr, r.stderr
