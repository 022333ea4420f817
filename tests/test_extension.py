"""A vehicle and a planner registered from outside the package run through ``nogo.plan``, the maps and the
reproduction without any other module changing: the registries are the only places they are named."""

import dataclasses
import math
import shutil

import numpy as np
import pytest

import nogo
from nogo.maps.runner import MapSpec, run_map
from nogo.planners.base import METHODS, ConfiguredPlanner, Method, register
from nogo.reference import own_reference
from nogo.result import Plan, path_plan
from nogo.scenario import Scenario
from nogo.vehicles import VEHICLES, FreeVehicle, register_vehicle


class HalfSpeed(FreeVehicle):
    """The free vehicle at half the scenario's speed: the same paths, twice the time."""

    name = "half-speed"
    summary = "the free vehicle at half speed"

    def on(self, scenario: Scenario) -> Scenario:
        return dataclasses.replace(scenario, speed=scenario.speed / 2)


@dataclasses.dataclass(frozen=True)
class StraightConfig:
    """Options of the straight-line planner (none)."""


class StraightPlanner(ConfiguredPlanner, config=StraightConfig, method="straight"):
    """The straight line from each start to the goal: a path that the judge refuses where a zone is in the way."""

    def plan_many(self, scenario: Scenario, starts: np.ndarray, headings=None) -> list[Plan]:
        goal = np.asarray(scenario.goal, dtype=float)
        out = []
        for start in np.atleast_2d(starts):
            points = np.array([start, goal])
            length = float(np.linalg.norm(goal - start))
            out.append(path_plan(self.method, points, np.array([0.0, length / scenario.speed]), length=length))
        return out


@pytest.fixture
def registered():
    register_vehicle(HalfSpeed())
    register(Method(name="straight", planner="test_extension:StraightPlanner", config="test_extension:StraightConfig",
                    plans="path", vectorised=True, summary="the straight line (a test-only planner)"))
    yield
    VEHICLES.pop("half-speed")
    METHODS.pop("straight")


def test_a_registered_vehicle_plans_through_the_exact_planner_and_its_reference(registered):
    s = Scenario()
    half = nogo.plan(s, "exact", vehicle="half-speed")
    full = nogo.plan(s, "exact")
    assert half.success and half.length == pytest.approx(full.length, rel=1e-12)
    assert half.travel_time == pytest.approx(2 * full.travel_time, rel=1e-12)
    (ref,) = own_reference(s, "exact", {"vehicle": "half-speed"})
    assert ref.vehicle == "half-speed" and ref.proven and ref.time == pytest.approx(half.travel_time, rel=1e-12)


def test_a_registered_vehicle_plans_through_ps(registered):
    pytest.importorskip("casadi")
    s = Scenario()
    half = nogo.plan(s, "ps", vehicle="half-speed")
    assert half.success and half.details["vehicle"] == "half-speed"
    assert half.travel_time == pytest.approx(2 * nogo.plan(s, "exact").travel_time, rel=1e-4)


def test_a_registered_planner_and_vehicle_map(registered, tmp_path):
    s = Scenario()
    straight = run_map(s, MapSpec("straight", extent=500.0, spacing=250.0), tmp_path / "straight")
    exact = run_map(s, MapSpec("exact", extent=500.0, spacing=250.0))
    # the straight line is the optimum exactly where the exact path is straight, and refused elsewhere
    for a, b in zip(straight.rows, exact.rows, strict=True):
        assert a.success == (math.isfinite(b.gap) and abs(b.travel_time - math.dist((a.x, a.y), s.goal) / s.speed)
                             < 1e-9), (a, b)
        assert not a.success or abs(a.gap) < 1e-12
    half = run_map(s, MapSpec("exact", extent=500.0, spacing=250.0, options={"vehicle": "half-speed"}))
    assert [r.success for r in half.rows] == [r.success for r in exact.rows]
    assert all(abs(h.exact_time - 2 * e.exact_time) < 1e-9 * e.exact_time and abs(h.gap) < 1e-9
               for h, e in zip(half.rows, exact.rows, strict=True) if e.success)
    assert "half-speed vehicle's exact time to the goal" in half.reference


def test_an_unknown_vehicle_is_refused_naming_the_field():
    with pytest.raises(nogo.NogoError, match="vehicle must be one of"):
        nogo.plan(Scenario(), "exact", vehicle="half-speed")


@pytest.mark.slow  # a reproduction (its agents trained small): about 30 s
def test_a_registered_planner_and_vehicle_appear_in_the_reproduction(registered, tmp_path, monkeypatch):
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("casadi")
    from nogo.maps.executor import SerialExecutor
    from nogo.report import experiments
    from nogo.report.agents import Budgets
    from nogo.report.reproduce import reproduce

    monkeypatch.setattr(experiments, "EXPERIMENTS", list(experiments.EXPERIMENTS))
    experiments.add_experiment(experiments.Experiment("straight line", "straight", map="straight",
                                                      figure="feasible_straight"))
    experiments.add_experiment(experiments.Experiment("exact half speed", "exact", {"vehicle": "half-speed"},
                                                      map="exact_half", figure="feasible_exact_half",
                                                      gap_figure=False))
    tiny = Budgets(stage1=300, stage2=200, general=300, heading_general=300, spacing=250.0, headings=2,
                   critic_search=0)
    results = reproduce(tmp_path, tiny, executor=SerialExecutor(), log=lambda *_: None)
    rows = {r["method"]: r for r in results["table"]}
    assert rows["straight line"]["grid_success"] is not None and not rows["straight line"]["success"]
    half = rows["exact half speed"]
    assert half["own_vehicle"] == "half-speed" and abs(half["own_gap"]) < 1e-9
    assert half["travel_time"] == pytest.approx(2 * rows["exact"]["travel_time"], rel=1e-12)
    md = (tmp_path / "report.md").read_text()
    for key in ("feasible_straight", "gap_straight", "feasible_exact_half"):
        assert (tmp_path / results["figures"][key]).is_file() and f"]({results['figures'][key]})" in md
    assert "| straight line |" in md and "| exact half speed |" in md
    shutil.rmtree(tmp_path / "agents")
