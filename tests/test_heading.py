"""The smart initial heading (``start_heading = "auto"``): along the first leg of the free vehicle's exact
shortest path, for every planner, the maps and the command line."""

import dataclasses
import json
import math

import numpy as np
import pytest

import nogo
from nogo.cli import main
from nogo.errors import NogoError, ScenarioError
from nogo.maps.headings import MAX_HEADINGS, grid_headings, run_heading_maps, write_summary
from nogo.maps.runner import MapSpec, run_map
from nogo.scenario import AUTO_HEADING, Scenario, builtin_scenario, load_scenario, point_is_free, scenario_from_dict
from nogo.shortest.visibility import graph_route
from nogo.vehicles.step import fixed_start_heading, initial_heading, initial_headings

BESIDE_THE_ZONE = [(180.0, 170.0), (200.0, 150.0), (160.0, 200.0), (240.0, 60.0), (100.0, 230.0)]
"""Paper starts beside the zone's north-east edge: heading at the goal they face into the zone."""


def _free_starts(s: Scenario, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    (x0, x1), (y0, y1) = s.bounds
    pts = [p for p in rng.uniform([x0, y0], [x1, y1], size=(4 * n, 2)) if point_is_free(s, tuple(p))]
    return np.array(pts[:n])


@pytest.mark.parametrize("name", ["paper", "three_zones", "goal_behind"])
def test_auto_heads_along_the_first_leg_of_the_shortest_path(name):
    """The heading from each start along the first segment of the exact planner's path, and where the line
    to the goal is blocked, to the end of the first leg of the visibility graph built with that start in it
    (independent of the goal graph; one zone: the closed-form branch against the graph)."""
    s = dataclasses.replace(builtin_scenario(name), start_heading=AUTO_HEADING)
    starts = _free_starts(s, 40, seed=3)
    headings = initial_headings(s, starts)
    blocked = 0
    for p, h, path in zip(starts, headings, nogo.plan_many(s, starts, "exact"), strict=False):
        assert -math.pi <= h < math.pi and initial_heading(s, p) == h
        first = np.asarray(path.points[1]) - p
        assert abs(math.remainder(h - math.atan2(first[1], first[0]), 2 * math.pi)) < 1e-9
        if path.length > math.dist(p, s.goal) + 1e-6:
            blocked += 1
            leg = graph_route(dataclasses.replace(s, start=tuple(p))).legs[0]
            assert leg.zone == -1  # a start off every circle leaves on a straight leg
            assert abs(math.remainder(h - math.atan2(leg.b[1] - p[1], leg.b[0] - p[0]), 2 * math.pi)) < 1e-9
    assert blocked >= 3


def test_auto_heading_in_files_and_round_trips(tmp_path):
    path = tmp_path / "auto.toml"
    path.write_text('start = [400.0, 400.0]\nstart_heading = "auto"\n')
    s = load_scenario(path)
    assert s.start_heading == AUTO_HEADING
    assert scenario_from_dict(s.to_dict()) == s
    for bad, match in (("north", "start_heading.*'auto'"), (math.nan, "start_heading"), (True, "start_heading")):
        with pytest.raises(ScenarioError, match=match):
            dataclasses.replace(s, start_heading=bad)


def test_fixed_start_heading_resolves_auto_and_keeps_free_free():
    s = Scenario()
    assert fixed_start_heading(s) is None
    assert fixed_start_heading(dataclasses.replace(s, start_heading=0.5)) == 0.5
    auto = dataclasses.replace(s, start_heading=AUTO_HEADING)
    route = graph_route(s)
    assert fixed_start_heading(auto) == pytest.approx(math.atan2(route.legs[0].b[1] - 400, route.legs[0].b[0] - 400),
                                                      abs=1e-12)


@pytest.mark.parametrize("name", ["paper", "separate", "goal_behind"])
def test_the_turn_limited_optimum_from_auto_is_the_free_optimum(name):
    """Starting along the first leg, the turn-limited vehicle needs no turn the free one does not make."""
    s = dataclasses.replace(builtin_scenario(name), start_heading=AUTO_HEADING)
    starts = _free_starts(s, 15, seed=5)
    free = nogo.plan_many(s, starts, "exact")
    turn = nogo.plan_many(s, starts, "exact", vehicle="turn-limited")
    for f, t in zip(free, turn, strict=False):
        assert t.success == f.success
        if f.success:
            assert t.length == pytest.approx(f.length, rel=1e-9)
    # and not by accident: heading at the goal, the turn-limited paths are longer where the line is blocked
    at_goal = nogo.plan_many(dataclasses.replace(s, start_heading=None), starts, "exact", vehicle="turn-limited")
    assert any(g.success and g.length > f.length + 1e-3 for g, f in zip(at_goal, free, strict=False))


def test_ps_from_auto_pins_that_heading_and_finds_the_free_optimum():
    pytest.importorskip("casadi")
    s = dataclasses.replace(Scenario(), start_heading=AUTO_HEADING)
    exact = nogo.plan(s, "exact")
    for vehicle in ("free", "turn-limited"):
        p = nogo.plan(s, "ps", vehicle=vehicle)
        assert p.success
        assert p.length == pytest.approx(exact.length, rel=5e-4)
        first = np.asarray(p.points[1]) - np.asarray(p.points[0])
        assert abs(math.remainder(math.atan2(first[1], first[0]) - fixed_start_heading(s), 2 * math.pi)) < 1e-3


def test_auto_turns_proven_infeasible_starts_feasible():
    """The step vehicle's reference: starts it proves infeasible heading at the goal are feasible heading along
    the first leg, with a judged path, fewest steps proven."""
    s = Scenario()
    starts = np.array(BESIDE_THE_ZONE)
    at_goal = nogo.plan_many(s, starts, "step-optimum")
    auto = nogo.plan_many(dataclasses.replace(s, start_heading=AUTO_HEADING), starts, "step-optimum")
    for g, a in zip(at_goal, auto, strict=False):
        assert g.details["class"] == "infeasible"
        assert a.details["class"] == "feasible" and a.success and a.details["optimal"]
        rollout = nogo.plan(dataclasses.replace(s, start=tuple(a.points[0]), start_heading=AUTO_HEADING),
                            "pursuit")
        assert rollout.success


def test_a_map_takes_the_scenarios_heading_unless_told():
    """MapSpec(heading=None) follows the scenario's start_heading, "goal" overrides it, "auto" as the key."""
    spec = dict(extent=500.0, spacing=50.0)
    auto = dataclasses.replace(Scenario(), start_heading=AUTO_HEADING)
    from_scenario = run_map(auto, MapSpec("pursuit", **spec))
    told = run_map(Scenario(), MapSpec("pursuit", heading=AUTO_HEADING, **spec))
    assert [r.success for r in from_scenario.rows] == [r.success for r in told.rows]
    assert from_scenario.success_rate == 1.0
    goal = run_map(auto, MapSpec("pursuit", heading="goal", **spec))
    plain = run_map(Scenario(), MapSpec("pursuit", **spec))
    assert [(r.success, r.travel_time) for r in goal.rows] == [(r.success, r.travel_time) for r in plain.rows]
    assert goal.success_rate < 1.0
    with pytest.raises(NogoError, match="heading must be 'goal', 'auto' or a number"):
        MapSpec("pursuit", heading="north")


def test_env_starts_along_the_first_leg():
    from nogo.envs.nogo_env import NoGoEnv
    s = dataclasses.replace(Scenario(), start_heading=AUTO_HEADING)
    env = NoGoEnv(s)
    env.reset(seed=0)
    assert env.heading == pytest.approx(fixed_start_heading(s), abs=1e-12)


def test_cli_heading_auto(tmp_path, capsys):
    assert main(["plan", "--method", "step-optimum", "--start", "180", "170", "--heading", "auto", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and out["details"]["class"] == "feasible"
    assert main(["plan", "--method", "step-optimum", "--start", "180", "170", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["reason"] == "infeasible"
    assert main(["plan", "--method", "exact", "--heading", "auto"]) == 2
    assert "--heading: the free vehicle's exact path" in capsys.readouterr().err
    for command in (["plan"], ["map", "--method", "pursuit", "--out", str(tmp_path / "m")]):
        with pytest.raises(SystemExit) as stop:
            main([*command, "--heading", "north"])
        assert stop.value.code == 2
        assert "--heading: expected 'goal', 'auto' or a number of radians" in capsys.readouterr().err


# ---- maps over headings ---------------------------------------------------------------------------------


def test_grid_headings_go_round_the_circle_from_zero():
    h = grid_headings(16)
    assert len(h) == 16 and h[0] == 0.0 and ((h >= -math.pi) & (h < math.pi)).all()
    assert np.allclose(np.sort(np.mod(h, 2 * math.pi)), 2 * math.pi * np.arange(16) / 16, atol=1e-12)
    for bad in (0, -3, 2.5, MAX_HEADINGS + 1):
        with pytest.raises(NogoError, match="headings"):
            grid_headings(bad)


@pytest.mark.slow  # about 2 s
def test_classes_only_decides_the_same_classes_faster():
    """The vehicle reference without the search for fewer steps: same class and a judged path where
    feasible, its steps never below the proven fewest; starts headed into and away from the zone."""
    s = Scenario()
    starts = np.array([*BESIDE_THE_ZONE, (100.0, 230.0), (-300.0, 300.0), (300.0, -300.0), (-450.0, 0.0)])
    headings = np.where(np.arange(len(starts)) < len(BESIDE_THE_ZONE), initial_headings(s, starts), 0.0)
    full = nogo.plan_many(s, starts, "step-optimum", headings=headings)
    quick = nogo.plan_many(s, starts, "step-optimum", headings=headings, classes_only=True)
    for f, q in zip(full, quick, strict=False):
        assert q.details["class"] == f.details["class"]
        if f.success:
            assert q.success and q.details["steps"] >= f.details["steps"]
    assert {f.details["class"] for f in full} == {"feasible", "infeasible"}
    with pytest.raises(NogoError, match="classes_only must be True or False"):
        nogo.plan(s, "step-optimum", classes_only="yes")


def test_heading_maps_against_the_vehicle_at_each_heading(tmp_path):
    s = Scenario()
    spec = MapSpec("pursuit", extent=250.0, spacing=50.0)
    maps = run_heading_maps(s, spec, 4, tmp_path / "h")
    assert sum(x.infeasible for x in maps.summaries) > 0 and sum(x.feasible for x in maps.summaries) > 0
    assert [m.spec.heading for m in maps.maps] == list(grid_headings(4))
    for k, (result, reference, summary) in enumerate(zip(maps.maps, maps.references, maps.summaries, strict=False)):
        alone = run_map(s, dataclasses.replace(spec, heading=float(maps.headings[k])))
        assert [r.success for r in result.rows] == [r.success for r in alone.rows]
        assert reference.spec.method == "step-optimum" and reference.spec.options == {"classes_only": True}
        assert summary.feasible + summary.infeasible + summary.unknown == summary.starts == len(result.rows)
        assert summary.beyond == 0 and summary.reached == summary.reached_feasible
    write_summary(maps, tmp_path / "h" / "headings.csv")
    lines = (tmp_path / "h" / "headings.csv").read_text().splitlines()
    assert len(lines) == 1 + 4 + 1 and lines[-1].startswith(f"all,,{4 * len(maps.maps[0].rows)},")
    assert np.nanmax(maps.grid_count()) == 4 and np.nanmin(maps.grid_count()) < 4
    with pytest.raises(NogoError, match="sets each start heading itself"):
        run_heading_maps(s, dataclasses.replace(spec, heading=0.0), 4)
    # the vehicle's own map over headings is its own reference
    own = run_heading_maps(s, MapSpec("step-optimum", extent=500.0, spacing=250.0, options={"classes_only": True}), 2)
    assert all(m is r for m, r in zip(own.maps, own.references, strict=False))


@pytest.mark.slow
def test_cli_map_over_headings_writes_and_resumes(tmp_path, capsys):
    out = tmp_path / "m"
    args = ["map", "--method", "pursuit", "--headings", "2", "--spacing", "250", "--out", str(out)]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert "pursuit over 2 headings" in first
    for name in ("headings.csv", "headings.png", "headings_summary.png", "heading_00/map.csv",
                 "heading_01/feasibility.png", "vehicle/heading_01/classes.png"):
        assert (out / name).is_file(), name
    assert main(args) == 0  # every heading's map is complete: resumed, nothing recomputed
    assert capsys.readouterr().out.splitlines()[-1] == first.splitlines()[-1]
    assert main([*args, "--heading", "0"]) == 2
    assert "--heading: a map over --headings" in capsys.readouterr().err
    shared = ["--reference-out", str(out / "vehicle")]  # another method's run shares the vehicle's maps
    assert main(["map", "--method", "exact", "--headings", "2", "--spacing", "250", "--out", str(tmp_path / "e"),
                 *shared]) == 0
    assert not (tmp_path / "e" / "vehicle").exists() and "exact over 2 headings" in capsys.readouterr().out
    assert main(["map", "--method", "exact", "--spacing", "250", "--out", str(tmp_path / "x"), *shared]) == 2
    assert "--reference-out applies to a map over --headings" in capsys.readouterr().err
