"""The full-information reference where zones move or appear: PS with time-varying path constraints, held
between a proven lower bound and an independent brute force, equal to the static optimum where the motion
cannot matter, and verified between its points against the zones' motion."""

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("casadi")

import nogo
from conftest import densely_clear
from nogo.reference import full_information, static_lower_bound
from nogo.scenario import builtin_names, builtin_scenario
from nogo.threats import random_threats, witness
from nogo.zone import Zone
from test_ps import _forbid_the_exact_planner


def paper_with(*zones):
    return dataclasses.replace(builtin_scenario("paper"), zones=zones)


def length(points) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def test_a_zone_that_barely_moves_gives_the_static_optimum():
    best = nogo.plan(builtin_scenario("paper"), "exact").travel_time
    slow = full_information(paper_with(Zone((0.0, 0.0), 240.0, velocity=(1e-3, 0.0))))
    assert slow.plan.success and slow.plan.details["oracle"].startswith("none")
    assert 0 <= slow.time / best - 1 < 5e-4


@pytest.mark.slow  # a PS solve of 330 iterations from the grid guesses: about 4 s
def test_a_threat_that_appears_before_it_can_be_reached_is_the_static_zone():
    s = builtin_scenario("popup")
    pop = next(z for z in s.zones if z.appears_at > 0)
    assert math.dist(s.start, pop.center) - pop.radius > s.speed * pop.appears_at  # nothing reaches it sooner
    exact = nogo.plan(dataclasses.replace(s, zones=tuple(Zone(z.center, z.radius) for z in s.zones)), "exact")
    ref = full_information(s)
    assert ref.plan.success and 0 <= ref.time / exact.travel_time - 1 < 1e-4
    assert ref.time > ref.lower_bound * 1.1  # the pop-up costs the detour the bound does not see


def test_a_zone_that_appears_after_the_vehicle_has_passed_costs_nothing():
    late = Zone((100.0, -300.0), 80.0, appears_at=30.0)
    ref = full_information(paper_with(Zone((0.0, 0.0), 240.0), late))
    assert ref.plan.success and abs(ref.bound_gap) < 5e-4


def test_a_patrol_that_has_crossed_before_the_vehicle_comes_leaves_the_straight_line():
    gone = paper_with(Zone((300.0, -300.0), 100.0, velocity=(-200.0, 0.0)))  # past the line within 2 s
    ref = full_information(gone)
    assert ref.plan.success and ref.time == pytest.approx(5.0, abs=1e-6) and abs(ref.bound_gap) < 1e-9


@pytest.mark.slow  # 3 PS solves of moving zones from the grid guesses: about 5 s
@pytest.mark.parametrize("name", builtin_names(moving=True))
def test_the_reference_solves_every_moving_built_in_without_the_exact_planner(name, monkeypatch):
    s = builtin_scenario(name)
    bound, w = static_lower_bound(s), witness(s)
    _forbid_the_exact_planner(monkeypatch)
    ref = nogo.plan(s, "ps")
    assert ref.success, ref.reason
    assert densely_clear(s, ref.points, ref.times)
    assert ref.travel_time >= bound - 1e-9
    assert w is not None and ref.travel_time <= length(w) / s.speed * (1 + 1e-3)


@pytest.mark.slow  # 12 scenarios: about 6 s
def test_the_reference_lies_between_the_bound_and_a_brute_force_on_random_threats():
    scenarios = random_threats(12, seed=5)
    assert sum(any(z.dynamic for z in s.zones) for s in scenarios) >= 8
    for s in scenarios:
        ref = full_information(s)
        assert ref.plan.success, (s.name, ref.plan.reason)
        assert densely_clear(s, ref.plan.points, ref.plan.times), s.name
        assert ref.time >= ref.lower_bound * (1 - 1e-7), s.name  # never below it but by rounding
        assert ref.time <= length(witness(s)) / s.speed * (1 + 1e-3), s.name


def test_a_path_through_a_moving_zone_is_never_the_reference():
    s = builtin_scenario("patrol")
    straight = nogo.plan(dataclasses.replace(s, zones=s.zones[1:]), "exact")  # blind to the patrol
    assert not nogo.result.judge_plan(s, straight).success
    ref = full_information(s)
    assert ref.plan.success and ref.time > straight.travel_time

