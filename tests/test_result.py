import dataclasses
import importlib
import json
import math

import numpy as np
import pytest

from nogo.errors import NogoError
from nogo.result import Plan, judge_path, judge_paths, judge_plan, path_plan
from nogo.scenario import Scenario, Zone


def test_a_path_that_cuts_a_zone_between_samples_fails(paper):
    # both samples are outside the zone (|p| > 240), the segment between them passes 100 from the centre
    pts = np.array([[400.0, 400.0], [500.0, 100.0], [-300.0, 100.0], [-200.0, -400.0]])
    assert (np.linalg.norm(pts, axis=1) > 240).all()
    v = judge_path(paper, pts, stop_at_goal=False)
    assert not v.success and v.reason == "entered_zone" and v.segment == 1
    assert abs(math.hypot(*v.point) - 240.0) < 1e-5


def test_a_path_round_the_zone_succeeds(paper):
    pts = np.array([[400.0, 400.0], [400.0, -400.0], [-200.0, -400.0]])
    assert judge_path(paper, pts, stop_at_goal=False).success


def test_leaving_the_bounds_fails(paper):
    pts = np.array([[400.0, 400.0], [700.0, 0.0], [-200.0, -400.0]])
    v = judge_path(paper, pts, stop_at_goal=False)
    assert v.reason == "out_of_bounds" and v.point[0] == 600.0


def test_reaching_the_neighbourhood_between_samples(paper):
    # a rollout whose last segment passes 30 from the goal, ending beyond it
    pts = np.array([[400.0, -370.0], [-100.0, -370.0], [-400.0, -370.0]])
    v = judge_path(paper, pts, stop_at_goal=True)
    assert v.success and v.reason == "reached" and v.segment == 1
    assert not judge_path(paper, pts, stop_at_goal=False).success  # a complete path must end there


def test_first_event_decides_a_rollout():
    s = Scenario(goal=(-300.0, 0.0), start=(400.0, 0.0), goal_radius=50.0)
    # this segment crosses the zone before it reaches the goal's neighbourhood
    v = judge_path(s, np.array([[400.0, 0.0], [-300.0, 0.0]]), stop_at_goal=True)
    assert v.reason == "entered_zone"


def test_a_path_that_never_gets_there(paper):
    v = judge_path(paper, np.array([[400.0, 400.0], [500.0, 500.0]]))
    assert not v.success and v.reason == "not_reached"


def test_judge_plan_overrules_a_planner_that_claims_success(paper):
    pts = np.array([[400.0, 400.0], [-200.0, -400.0]])
    claimed = path_plan("fake", pts, np.array([0.0, 5.0]))
    judged = judge_plan(paper, claimed)
    assert claimed.success and not judged.success
    assert judged.reason == "entered_zone" and judged.details["planner_reason"] == "reached"
    assert math.isnan(judged.travel_time)


def test_plan_to_dict_is_json(paper):
    p = Plan("x", np.zeros((2, 2)), np.zeros(2), False, "timeout", math.nan, math.nan, 0.1, {"a": np.int64(3)})
    d = json.loads(json.dumps(p.to_dict()))
    assert d["length"] is None and d["details"]["a"] == 3 and d["points"] == [[0.0, 0.0], [0.0, 0.0]]


def test_plans_compare_by_value_and_hash_alike(paper):
    from nogo.planners import plan
    a, b = plan(paper, "exact"), plan(paper, "exact")
    a = dataclasses.replace(a, compute_seconds=1.0)
    b = dataclasses.replace(b, compute_seconds=1.0)
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    moved = dataclasses.replace(b, points=b.points + 1e-9)
    assert a != moved
    failed = dataclasses.replace(a, travel_time=math.nan)
    assert failed == dataclasses.replace(a, travel_time=math.nan)  # nan fields compare equal
    assert a != "a plan"


def test_the_result_module_is_not_shadowed():

    import nogo
    assert importlib.import_module("nogo.result").Plan is nogo.Plan
    assert callable(nogo.plan) and not hasattr(nogo.plan, "__path__")
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("nogo.plan")


def test_a_batch_is_judged_as_each_path_alone(paper):
    rng = np.random.default_rng(4)
    paths = [rng.uniform(-700, 700, (rng.integers(1, 6), 2)) for _ in range(200)] + [np.array([[np.nan, 0.0]])]
    for stop in (True, False):
        batch = judge_paths(paper, paths, stop)
        assert batch == [judge_paths(paper, [p], stop)[0] for p in paths]
    assert {v.reason for v in judge_paths(paper, paths)} >= {"entered_zone", "out_of_bounds"}


def judge_cases(scenario: Scenario, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Segments of every kind for the judge: random ones across the bounds, points, segments tangent to a
    zone and ending on the goal's circle (the open and the closed test), starting outside the bounds, running
    along their edge, and with infinite and nan coordinates."""
    rng = np.random.default_rng(seed)
    (x0, x1), (y0, y1) = scenario.bounds
    p0 = rng.uniform([x0 - 100, y0 - 100], [x1 + 100, y1 + 100], (3000, 2))
    p1 = p0 + rng.normal(0.0, 150.0, p0.shape)
    edge = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    special = [[p0[0], p0[0]], *([c, c] for c in edge), [edge[0], edge[1]], [edge[1], [x1 + 1e-9, 0.0]]]
    for z in scenario.zones:
        (cx, cy), r = z.center, z.radius
        special += [[[cx - 2 * r, cy + r], [cx + 2 * r, cy + r]], [[cx - 2 * r, cy + r - 1e-7], [cx, cy + r - 1e-7]],
                    [[cx + r, cy], [cx + r, cy]], [[cx, cy], [cx, cy + 3 * r]]]
    (gx, gy), g = scenario.goal, scenario.goal_radius
    special += [[[gx + 3 * g, gy], [gx + g, gy]], [[gx - 2 * g, gy + g], [gx + 2 * g, gy + g]],
                [[gx + g, gy], [gx + g, gy]], [[0.0, 0.0], [np.inf, 0.0]], [[np.nan, 0.0], [1.0, 1.0]],
                [[1e300, -1e300], [-1e300, 1e300]], [[0.0, np.inf], [0.0, -np.inf]]]
    special = np.array(special, dtype=float)
    return np.concatenate([p0, special[:, 0]]), np.concatenate([p1, special[:, 1]])


@pytest.mark.parametrize("with_goal", [True, False])
def test_the_compiled_judge_gives_numpys_answers_bit_for_bit(with_goal):
    pytest.importorskip("numba")
    from nogo.geometry import first_segment_events, first_segment_events_each
    from nogo.kernels import first_segment_events as compiled
    from nogo.result import judge_arrays

    s = Scenario(zones=(Zone((0.0, 0.0), 240.0), Zone((300.0, -250.0), 80.0)))
    p0, p1 = judge_cases(s)
    arrays = judge_arrays(s, with_goal)
    code, t = first_segment_events(p0, p1, *arrays)
    assert set(np.unique(code)) == ({-1, 0, 1, 2} if with_goal else {-1, 0, 1})
    assert np.isinf(t).any() and ((t > 0) & (t < 1)).any()
    c, tc = compiled(p0, p1, *arrays)
    assert np.array_equal(c, code) and np.array_equal(tc, t, equal_nan=True)
    with np.errstate(all="ignore"):  # the loop form in plain Python, as compiled: on the special cases
        c, tc = first_segment_events_each(p0[-60:], p1[-60:], *arrays)
    assert np.array_equal(c, code[-60:]) and np.array_equal(tc, t[-60:], equal_nan=True)


def test_either_form_of_the_judge_gives_each_path_the_same_verdict(paper, monkeypatch):
    # the judge's backend is chosen explicitly (nogo.result.set_judge_backend); both give the same verdicts
    pytest.importorskip("numba")
    from nogo.result import judge_backend, set_judge_backend
    rng = np.random.default_rng(5)
    paths = [rng.uniform(-700, 700, (rng.integers(1, 8), 2)) for _ in range(300)]
    paths += [np.array([[400.0, 400.0], [500.0, 100.0], [-300.0, 100.0], [-200.0, -400.0]]),
              np.array([[400.0, -370.0], [-100.0, -370.0], [-400.0, -370.0]])]
    before = judge_backend()
    set_judge_backend("numpy")
    by_numpy = [judge_paths(paper, paths, stop) for stop in (True, False)]
    assert by_numpy[0][-2].reason == "entered_zone" and by_numpy[0][-1].reason == "reached"
    assert {v.reason for v in by_numpy[0]} == {"entered_zone", "out_of_bounds", "reached", "not_reached"}
    set_judge_backend("compiled")
    try:
        assert judge_backend() == "compiled"
        assert [judge_paths(paper, paths, stop) for stop in (True, False)] == by_numpy
    finally:
        set_judge_backend(before)
    with pytest.raises(NogoError, match="judge backend"):
        set_judge_backend("gpu")
