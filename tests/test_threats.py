"""Random threat scenarios: reproducible, in the layouts' two streams, inside the documented distribution and
each reachable by its witness path; the moving built-ins listed apart from the static ones."""

import math

import numpy as np
import pytest

import nogo
from nogo.layouts import HELD_OUT, TUNING
from nogo.result import judge_paths
from nogo.scenario import builtin_names, builtin_scenario, replace_unchecked
from nogo.threats import ThreatDistribution, random_threats, reaction_distance, witness
from nogo.vehicles.step import advance


def test_threats_are_reproducible_and_the_streams_disjoint():
    a = random_threats(5, seed=2)
    assert a == random_threats(5, seed=2)
    held = random_threats(5, seed=2, stream=HELD_OUT)
    assert {repr(s.zones) for s in a}.isdisjoint({repr(s.zones) for s in held})
    assert random_threats(5, seed=3, stream=TUNING) != a


def test_every_threat_scenario_is_in_the_distribution_and_has_a_clear_witness():
    d = ThreatDistribution()
    scenarios = random_threats(30, seed=8, stream=HELD_OUT)
    moving = [z for s in scenarios for z in s.zones if z.velocity != (0.0, 0.0)]
    popups = [z for s in scenarios for z in s.zones if z.appears_at > 0]
    assert moving and popups
    assert all(math.hypot(*z.velocity) <= d.top_speed * scenarios[0].speed for z in moving)
    assert all(d.popup_radius[0] <= z.radius <= d.popup_radius[1] and z.velocity == (0.0, 0.0) for z in popups)
    for s in scenarios:
        w = witness(s)
        assert w is not None and judge_paths(s, [w], stop_at_goal=False)[0].success
        assert all(math.dist(s.start, z.center) > z.radius for z in s.zones if z.appears_at == 0)
        for z in (z for z in s.zones if z.appears_at > 0):  # every vehicle can still turn away once it is known
            assert math.dist(s.start, z.center) - z.radius >= s.speed * z.appears_at + reaction_distance(s, z.radius)


@pytest.mark.parametrize("radius", [50.0, 100.0, 150.0])
def test_the_reaction_distance_is_what_a_hardest_turn_needs(radius):
    # a step vehicle heading at a zone's centre, turning its most from the next decision on (one step later)
    s = builtin_scenario("paper")

    def clears(edge: float) -> bool:
        zone = nogo.Zone((edge + radius, 0.0), radius)
        pos, phi, points = np.zeros((1, 2)), np.zeros(1), [np.zeros(2)]
        for k in range(40):
            pos, phi = advance(pos, phi, np.array([0.0 if k == 0 else s.max_turn]), s.step_length)
            points.append(pos[0])
        scene = replace_unchecked(s, start=(0.0, 0.0), zones=(zone,), bounds=((-2e3, 2e3), (-2e3, 2e3)))
        return judge_paths(scene, [np.array(points)], stop_at_goal=False)[0].reason != "entered_zone"

    need = reaction_distance(s, radius)
    assert clears(need) and not clears(0.7 * need)  # tight for the continuous turn; the step vehicle turns sooner


def test_the_witness_is_none_where_a_zone_sits_on_the_goal_when_any_path_arrives():
    s = builtin_scenario("patrol")
    parked = nogo.Zone(s.goal, 150.0, appears_at=0.5)  # appears on the goal before anyone gets there
    blocked = nogo.scenario.replace_unchecked(s, zones=(*s.zones, parked))
    assert witness(blocked) is None
    pytest.importorskip("casadi")
    assert not nogo.plan(blocked, "ps").success


def test_moving_built_ins_are_listed_apart():
    static, moving = builtin_names(), builtin_names(moving=True)
    assert set(moving) == {"patrol", "popup", "pincer"} and not set(static) & set(moving)
    assert all(any(z.dynamic for z in builtin_scenario(n).zones) for n in moving)
    assert not any(z.dynamic for n in static for z in builtin_scenario(n).zones)


def test_bad_arguments_are_refused_naming_them():
    with pytest.raises(nogo.NogoError, match="n must be"):
        random_threats(-1)
    with pytest.raises(nogo.NogoError, match="stream"):
        random_threats(1, stream=9)
    assert np.isfinite(len(random_threats(0)))


def test_nogo_plan_on_a_moving_scenario_gives_the_bound_not_an_exact_optimum(capsys):
    import json

    from nogo.cli import main
    assert main(["plan", "--scenario", "patrol", "--method", "exact", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["exact_length"] is None and out["lower_bound_time"] == pytest.approx(5.0)
    assert not out["success"] and out["reason"] == "entered_zone"  # planned blind to the patrol's motion
    assert main(["plan", "--scenario", "popup", "--method", "pursuit"]) == 0
    assert "lower bound" in capsys.readouterr().out
