import math

import pytest

from nogo.errors import ScenarioError
from nogo.scenario import Scenario, Zone, builtin_scenario, load_scenario, point_is_free, scenario_from_dict

PAPER_TOML = """
name = "paper"
start = [400.0, 400.0]
goal = [-200.0, -400.0]
speed = 200.0
dt = 0.25
goal_radius = 50.0
max_steps = 24
bounds = [[-600.0, 600.0], [-600.0, 600.0]]
[[zones]]
center = [0.0, 0.0]
radius = 240.0
"""


def test_builtin_paper_is_the_papers_case():
    s = builtin_scenario("paper")
    assert s.start == (400.0, 400.0) and s.goal == (-200.0, -400.0)
    assert s.speed == 200.0 and s.dt == 0.25 and s.step_length == 50.0
    assert s.zones == (Zone((0.0, 0.0), 240.0),)
    assert s.max_steps == 24


def test_toml_with_the_documented_keys_gives_the_builtin(tmp_path):
    f = tmp_path / "paper.toml"
    f.write_text(PAPER_TOML)
    assert load_scenario(f) == builtin_scenario("paper")


def test_several_zones_and_integers_accepted(tmp_path):
    f = tmp_path / "two.toml"
    f.write_text('start = [500, 500]\n[[zones]]\ncenter = [0, 0]\nradius = 100\n'
                 '[[zones]]\ncenter = [200, -100]\nradius = 80.5\n')
    s = load_scenario(f)
    assert s.zones[1] == Zone((200.0, -100.0), 80.5)
    assert isinstance(s.start[0], float)


def test_round_trip_through_dict():
    s = Scenario(start_heading=0.3, zones=(Zone((1.0, 2.0), 3.0),))
    assert scenario_from_dict(s.to_dict()) == s


@pytest.mark.parametrize("data, field, words", [
    ({"start": [0.0, 10.0]}, "start", "inside zones[0]"),
    ({"start": [240.0, 0.0]}, "start", "on the edge of zones[0]"),
    ({"goal": [100.0, 100.0]}, "goal", "inside"),
    ({"start": [math.nan, 1.0]}, "start", "finite"),
    ({"goal": [math.inf, 1.0]}, "goal", "finite"),
    ({"speed": 0.0}, "speed", "positive"),
    ({"speed": -3.0}, "speed", "positive"),
    ({"dt": 0}, "dt", "positive"),
    ({"dt": math.nan}, "dt", "finite"),
    ({"goal_radius": -1.0}, "goal_radius", "positive"),
    ({"max_steps": 0}, "max_steps", "positive"),
    ({"max_steps": 2.5}, "max_steps", "integer"),
    ({"zones": [{"center": [0, 0], "radius": 0}]}, "zones[0].radius", "positive"),
    ({"zones": [{"center": [0, 0], "radius": -5}]}, "zones[0].radius", "positive"),
    ({"zones": [{"center": [0, 0]}]}, "zones[0].radius", "missing"),
    ({"zones": [{"center": [0, 0], "radius": 9, "radiuss": 1}]}, "zones[0].radiuss", "did you mean 'radius'"),
    ({"zones": []}, "zones", "at least one"),
    ({"bounds": [[-100.0, 100.0], [-100.0, 100.0]]}, "start", "outside the bounds"),
    ({"bounds": [[600.0, -600.0], [-600.0, 600.0]]}, "bounds", "below"),
    ({"strat": [1.0, 2.0]}, "strat", "did you mean 'start'"),
    ({"start": "north"}, "start", "expected [x, y]"),
    ({"start": [1.0, 2.0, 3.0]}, "start", "expected [x, y]"),
    ({"speed": "fast"}, "speed", "expected a number"),
    ({"speed": True}, "speed", "expected a number"),
    ({"name": 3}, "name", "expected a string"),
    ({"max_turn": 4.0}, "max_turn", "at most pi"),
    ({"start": [1e155, 1e155], "goal": [-1e155, -1e155], "bounds": [[-1e156, 1e156], [-1e156, 1e156]]}, "start",
     "rescale"),
    ({"bounds": [[-1e9, 1e9], [-600, 600]]}, "bounds", "rescale"),
    ({"zones": [{"center": [0, 0], "radius": 1e-6}]}, "zones[0].radius", "outside [0.001"),
    ({"zones": [{"center": [1e9, 0], "radius": 5}]}, "zones[0].center", "rescale"),
    ({"speed": 1e308, "dt": 10.0}, "speed", "speed * dt"),
    ({"speed": 1e-300}, "speed", "speed * dt"),
    ({"max_steps": 10**12}, "max_steps", "at most 10000"),
    ({"max_steps": 1e20}, "max_steps", "integer"),
])
def test_bad_input_names_the_field(data, field, words):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data)
    assert err.value.field == field
    assert words in str(err.value)
    assert f"'{field}'" in str(err.value)


def test_python_construction_is_validated_too():
    with pytest.raises(ScenarioError, match="'speed'"):
        Scenario(speed=-1.0)
    with pytest.raises(ScenarioError, match="'start'"):
        Scenario().with_start(0.0, 0.0)


def test_missing_and_invalid_files(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("start = [1, ")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(bad)


def test_scenario_files_that_are_not_text(tmp_path):
    raw = tmp_path / "latin1.toml"
    raw.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ScenarioError, match="not UTF-8"):
        load_scenario(raw)
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbfname = 'with a byte-order mark'\n")
    assert load_scenario(bom).name == "with a byte-order mark"
    with pytest.raises(ScenarioError, match="larger than"):
        load_scenario("/dev/zero")


def test_a_large_scenario_is_judged_exactly():
    """At 1e7 length units the judge still tells a path 1e-5 outside a zone from one through it."""
    from nogo.result import judge_path
    k = 1e7 / 600
    s = Scenario(start=(400.0 * k, 400.0 * k), goal=(-200.0 * k, -400.0 * k), goal_radius=50.0 * k, speed=200.0 * k,
                 bounds=((-600.0 * k, 600.0 * k), (-600.0 * k, 600.0 * k)), zones=(Zone((0.0, 0.0), 240.0 * k),))
    assert not judge_path(s, [s.start, s.goal], stop_at_goal=False).success
    r = 240.0 * k
    graze = [(-1e7 + 1, r + 1e-5), (1e7 - 1, r + 1e-5)]
    cut = [(-1e7 + 1, r - 1e-5), (1e7 - 1, r - 1e-5)]
    assert judge_path(s, graze).reason == "not_reached" and judge_path(s, cut).reason == "entered_zone"


def test_unknown_builtin():
    with pytest.raises(ScenarioError, match="no built-in"):
        builtin_scenario("moon")


def test_point_is_free(paper):
    assert point_is_free(paper, (400.0, 400.0))
    assert not point_is_free(paper, (0.0, 239.9))
    assert not point_is_free(paper, (0.0, 240.0))
    assert not point_is_free(paper, (700.0, 0.0))


def test_builtin_scenarios_load_and_are_listed(capsys):
    from nogo.cli import main
    from nogo.scenario import builtin_names
    names = builtin_names()
    assert names[0] == "paper" and {"three_zones", "separate", "narrow_gap", "goal_behind"} <= set(names)
    assert builtin_scenario("paper") == Scenario()
    assert all(len(builtin_scenario(n).zones) >= 2 for n in names if n != "paper")
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert all(n in out for n in names)
    assert main(["plan", "--scenario", "narrow_gap", "--json"]) == 0
    assert '"scenario": "narrow_gap"' in capsys.readouterr().out
