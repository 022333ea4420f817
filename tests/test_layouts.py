"""The random layouts: reproducible, two streams that never meet, every layout inside the documented
distribution and reachable, and the built-in scenarios inside it too."""

import math

import pytest

import nogo
from nogo.layouts import HELD_OUT, TUNING, LayoutDistribution, random_layouts
from nogo.scenario import builtin_names, builtin_scenario


def inside(s, d=LayoutDistribution()) -> bool:
    return (d.zones[0] <= len(s.zones) <= d.zones[1] and s.bounds == nogo.Scenario().bounds
            and all(d.radius[0] <= z.radius <= d.radius[1] and max(map(abs, z.center)) <= d.centres
                    for z in s.zones)
            and math.dist(s.start, s.goal) >= d.separation
            and all(math.dist(p, z.center) > z.radius + s.step_length for p in (s.start, s.goal) for z in s.zones))


def test_layouts_are_reproducible_and_the_streams_disjoint():
    a, b = random_layouts(6, seed=4), random_layouts(6, seed=4)
    assert a == b
    held = random_layouts(6, seed=4, stream=HELD_OUT)
    assert {s.to_dict()["zones"].__repr__() for s in a}.isdisjoint({s.to_dict()["zones"].__repr__() for s in held})
    assert random_layouts(6, seed=5, stream=TUNING) != a


def test_every_layout_is_in_the_distribution_and_reachable():
    layouts = random_layouts(40, seed=11, stream=HELD_OUT)
    assert all(inside(s) for s in layouts)
    assert all(nogo.plan(s, "exact").success for s in layouts)
    assert {len(s.zones) for s in layouts} == {1, 2, 3, 4, 5}


@pytest.mark.parametrize("name", builtin_names())
def test_the_built_ins_lie_inside_the_distribution(name):
    assert inside(builtin_scenario(name))


def test_bad_arguments_are_refused_naming_them():
    with pytest.raises(nogo.NogoError, match="n must be"):
        random_layouts(-1)
    with pytest.raises(nogo.NogoError, match="stream"):
        random_layouts(1, stream=7)
    with pytest.raises(nogo.NogoError, match="n must be"):
        random_layouts(10**9)
