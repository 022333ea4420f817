import json
import math

import numpy as np

from nogo.result import Plan, judge_path, judge_plan, path_plan
from nogo.scenario import Scenario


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
