"""The step vehicle's reference: classes with proofs, fewest steps with bounds, against hand-made cases and
a brute force over turn sequences written here from the paper's equations."""

import dataclasses
import math

import numpy as np
import pytest

from nogo.planners import plan, plan_many
from nogo.result import judge_path
from nogo.scenario import Scenario, Zone
from nogo.vehicles.step_optimum import StepOptimumConfig, heading_steps_bound, steps_lower_bound


def test_heading_straight_into_a_zone_with_a_small_turn_limit_is_infeasible():
    # from (0, 260) heading due south at a radius-240 zone, turning at most 0.05 rad a step: after one step of
    # 50 the vehicle is at y <= 260 - 50 cos(0.05) < 240, inside the zone, whatever it does
    s = Scenario(start=(0.0, 260.0), start_heading=-math.pi / 2, max_turn=0.05)
    p = plan(s, "step-optimum")
    assert not p.success and p.reason == "infeasible" and p.details["class"] == "infeasible"
    wide = ((-3000.0, 3000.0), (-3000.0, 3000.0))  # a turn radius of about 500: it needs room
    east = plan(Scenario(start=(0.0, 260.0), start_heading=0.0, max_turn=0.1, max_steps=200, bounds=wide),
                "vehicle", classes_only=True)
    assert east.details["class"] == "feasible" and east.success  # tangent to the zone: it gets round


def test_each_infeasible_class_names_its_proof():
    # a goal walled in by eight overlapping zones: no clear path for any vehicle, so no step bound either
    ring = tuple(Zone((120 * math.cos(a), 120 * math.sin(a)), 60.0) for a in np.arange(8) * math.pi / 4)
    walled = plan(Scenario(goal=(0.0, 0.0), zones=ring, goal_radius=20.0), "step-optimum")
    assert walled.details["class"] == "infeasible" and walled.details["proof"] == "unreachable"
    assert walled.details["steps_lower_bound"] is None and not walled.success
    # the paper's start needs 21 steps (1003.497 / 50 = 20.07): within 20 it is infeasible, by the bound
    short = plan(Scenario(), "step-optimum", steps=20)
    assert short.details["class"] == "infeasible" and short.details["proof"] == "steps"
    assert short.details["steps_lower_bound"] == 21
    assert plan(Scenario(), "step-optimum", steps=21).details["class"] == "feasible"  # the bound is tight here
    # beside the zone, headed into it: every turn sequence fails (the reachable-set proof)
    beside = plan(Scenario(start=(240.0, 100.0)), "step-optimum")
    assert beside.details["class"] == "infeasible" and beside.details["proof"] == "reachable_set"


def test_a_clear_straight_start_is_proven_optimal():
    s = Scenario(start=(-500.0, -400.0))  # 300 from the goal, straight: 250 to the neighbourhood, 5 steps
    p = plan(s, "step-optimum")
    assert p.success and p.details["steps"] == p.details["steps_lower_bound"] == 5 and p.details["optimal"]
    assert len(p.points) == 6 and p.travel_time == 5 * s.dt


def test_the_papers_start_takes_21_steps_proven():
    p = plan(Scenario(), "step-optimum")
    assert p.details["steps"] == p.details["steps_lower_bound"] == 21  # 1003.497 / 50 = 20.07


def test_lower_bound_is_the_exact_length_in_steps():
    s = Scenario()
    lb = steps_lower_bound(s, np.array([[400.0, 400.0], [-500.0, -400.0], [-200.0, -400.0]]))
    assert lb.tolist() == [21.0, 5.0, 0.0]


def _brute_force(s: Scenario, start, heading, turns, depth: int, n_steps: int):
    """Fewest steps to the neighbourhood over every sequence of ``depth`` turns from ``turns`` followed by
    straight flight or full turns, by the paper's eqs. (6)-(7) and a segment test written here; None: none."""
    goal = np.asarray(s.goal)
    grids = np.meshgrid(*([turns] * depth), indexing="ij")
    prefix = np.stack([g.ravel() for g in grids], axis=1)
    tails = [np.zeros(n_steps), np.full(n_steps, s.max_turn), np.full(n_steps, -s.max_turn)]
    best = None
    for tail in tails:
        seq = np.hstack([prefix, np.tile(tail, (len(prefix), 1))])[:, :n_steps]
        pos = np.tile(np.asarray(start, float), (len(seq), 1))
        phi = np.full(len(seq), heading)
        alive = np.ones(len(seq), dtype=bool)
        for k in range(n_steps):
            phi = phi + seq[:, k]
            new = pos + s.step_length * np.column_stack([np.cos(phi), np.sin(phi)])
            d = new - pos
            discs = [(np.asarray(z.center), z.radius - 1e-6, False) for z in s.zones]
            for centre, radius, is_goal in [*discs, (goal, s.goal_radius, True)]:
                w = pos - centre
                t = np.clip(-(d * w).sum(1) / (d * d).sum(1), 0, 1)
                dist = np.hypot(*(w + t[:, None] * d).T)
                if is_goal:
                    hit = alive & (dist <= radius)
                    if hit.any():
                        best = k + 1 if best is None else min(best, k + 1)
                    alive &= ~hit
                else:
                    alive &= dist >= radius
            (x0, x1), (y0, y1) = s.bounds
            alive &= (new[:, 0] >= x0) & (new[:, 0] <= x1) & (new[:, 1] >= y0) & (new[:, 1] <= y1)
            pos = new
    return best


@pytest.mark.slow  # about 2.5 s
def test_classes_and_bounds_agree_with_a_brute_force():
    s = Scenario()
    angles = np.linspace(-0.3, 1.9, 12)
    starts = np.column_stack([255.0 * np.cos(angles), 255.0 * np.sin(angles)])
    plans = plan_many(s, starts, "step-optimum", steps=48)
    heads = np.arctan2(s.goal[1] - starts[:, 1], s.goal[0] - starts[:, 0])
    turns = np.linspace(-s.max_turn, s.max_turn, 7)
    classes = set()
    for start, heading, p in zip(starts, heads, plans, strict=False):
        brute = _brute_force(s, start, heading, turns, 4, 48)
        classes.add(p.details["class"])
        if p.details["class"] == "infeasible":
            assert brute is None, start
        if brute is not None:
            assert p.details["steps_lower_bound"] <= brute, start
            assert (p.success and p.details["steps"] <= brute) or p.details["steps"] - brute <= 2
        if p.success:
            assert p.details["steps_lower_bound"] <= p.details["steps"]
    assert classes == {"feasible", "infeasible"}


def test_the_heading_bound_never_exceeds_a_path_and_counts_the_turn():
    """heading_steps_bound against the brute force above, from random starts within a few steps of the goal
    at random headings (turn limits 15-60 degrees, zones of radius 40-300, so some narrower than the turn and
    left out): never above a path it finds, and tighter than the free bound where the heading points away."""
    rng = np.random.default_rng(11)
    checked = raised = 0
    for _ in range(40):
        s = Scenario(zones=(Zone((0.0, 0.0), float(rng.uniform(40, 300))),), goal_radius=float(rng.uniform(20, 60)),
                     max_turn=math.radians(float(rng.uniform(15, 60))))
        while True:
            r, a = rng.uniform(60, 250), rng.uniform(-math.pi, math.pi)
            start = np.asarray(s.goal) + r * np.array([math.cos(a), math.sin(a)])
            if math.dist(start, (0, 0)) > s.zones[0].radius + 1 and math.dist(start, s.goal) > s.goal_radius:
                break
        heading = float(rng.uniform(-math.pi, math.pi))
        bound = heading_steps_bound(s, start, heading)
        brute = _brute_force(s, start, heading, np.linspace(-s.max_turn, s.max_turn, 7), 3, 12)
        if brute is not None:
            checked += 1
            assert bound <= brute, (start, heading, s.max_turn)
            raised += bound > steps_lower_bound(s, start[None])[0]
    assert checked >= 30 and raised >= 10
    # the paper's start headed north-east, away from the goal: 24 steps at least, not the free 21
    assert heading_steps_bound(Scenario(), (400.0, 400.0), math.pi / 4) == 24


def test_several_zones_agree_with_the_brute_force():
    from nogo.scenario import builtin_scenario
    s = builtin_scenario("three_zones")
    rng = np.random.default_rng(3)
    starts = []
    while len(starts) < 10:
        z = s.zones[rng.integers(len(s.zones))]
        a = rng.uniform(-math.pi, math.pi)
        p = np.asarray(z.center) + (z.radius + rng.uniform(2, 60)) * np.array([math.cos(a), math.sin(a)])
        if all(math.dist(p, w.center) > w.radius + 1 for w in s.zones) and math.dist(p, s.goal) > 60:
            starts.append(p)
    starts = np.array(starts)
    plans = plan_many(s, starts, "step-optimum", steps=48)
    heads = np.arctan2(s.goal[1] - starts[:, 1], s.goal[0] - starts[:, 0])
    turns = np.linspace(-s.max_turn, s.max_turn, 5)
    found = 0
    for start, heading, p in zip(starts, heads, plans, strict=False):
        brute = _brute_force(s, start, heading, turns, 4, 48)
        if p.details["class"] == "infeasible":
            assert brute is None, start
        if brute is not None:
            found += 1
            assert p.details["steps_lower_bound"] <= brute, start
            assert p.success and p.details["steps"] <= brute + 3
    assert found >= 3  # the brute force got somewhere: the comparison is not empty


def test_within_the_steps_allowed_the_search_proves_what_the_reachable_set_cannot():
    """Headed south-east, the zone to the north: the fewest steps are 14, proven (a path and the search's
    bound; the free bound is 11, the heading bound 13). With 13 allowed the vehicle survives every turn
    sequence (the reachable set proves nothing), so the proof is the search's: every sequence of at most 13
    steps is refuted; with 14, the certificate path."""
    s = Scenario(start=(85.0, -400.0), goal=(-270.0, 50.0), zones=(Zone((230.0, 60.0), 195.0),), max_turn=0.8,
                 start_heading=-1.09, max_steps=40)
    assert steps_lower_bound(s, np.array([s.start])).tolist() == [11.0] and heading_steps_bound(s, s.start, -1.09) == 13
    short = plan(s, "step-optimum", steps=13)
    assert short.details["class"] == "infeasible" and short.details["proof"] == "steps"
    assert short.details["steps_lower_bound"] == 14 and not short.success
    enough = plan(s, "step-optimum", steps=14)
    assert enough.success and enough.details["steps"] == enough.details["steps_lower_bound"] == 14


def test_zones_narrower_than_the_turn_leave_the_heading_bound_standing():
    """Two zones narrower than the smoothed path's turn (80 and 95 against r = 93.3, less delta): the heading
    bound leaves them out (it used to give up, 0) and counts the turn from a heading away from the goal, 16
    steps against the free 13; a 16-step path exists, so 16 is proven."""
    s = Scenario(start=(220.0, -220.0), goal=(-80.0, 380.0), start_heading=-0.5, max_steps=40,
                 zones=(Zone((-120.0, 190.0), 80.0), Zone((-250.0, 185.0), 95.0)))
    assert steps_lower_bound(s, np.array([s.start])).tolist() == [13.0]
    assert heading_steps_bound(s, s.start, -0.5) == 16
    p = plan(s, "step-optimum")
    assert p.success and p.details["steps"] == p.details["steps_lower_bound"] == 16


def test_a_path_longer_than_the_steps_allowed_is_no_certificate():
    """In the open, headed 2 rad off the goal, the fewest steps are 7 or 8 (a path of 8, a bound of 7). With 7
    allowed, the reachable set's search used to return the 9-step path its replay found as "feasible"; a
    feasible answer must fit the steps allowed."""
    s = Scenario(start=(0.0, 0.0), goal=(300.0, 0.0), zones=(Zone((0.0, -450.0), 100.0),), start_heading=2.0,
                 max_steps=40)
    for steps in (7, 8):
        p = plan(s, "step-optimum", steps=steps)
        assert p.details["class"] != "feasible" or p.details["steps"] <= steps, steps
        if p.success:
            assert judge_path(s, p.points, stop_at_goal=True).success and len(p.points) - 1 <= steps
    assert plan(s, "step-optimum", steps=8).details["steps"] == 8


def test_a_search_too_small_says_unknown_never_infeasible():
    s = Scenario(start=(240.0, 100.0))  # beside the zone heading into it: it takes a few steps to prove
    proven = plan(s, "step-optimum")
    assert proven.details["class"] == "infeasible"
    tiny = plan(s, "step-optimum", splits=(1,), max_depth=1)
    assert tiny.details["class"] == "unknown" and tiny.reason == "unknown"


def test_the_proof_tries_more_boxes_where_the_first_cap_leaves_it_unknown():
    """A start heading north-east out of the bounds' corner with 17-degree turns (turning circle 167, beyond
    the bounds either way; a random layout's): under ``max_nodes`` boxes a depth the proof stops unknown, with
    ``proof_nodes`` it closes (every turn sequence leaves the bounds), and pursuit's failure stays no proof."""
    s = Scenario(zones=(Zone((-92.39907070568538, -233.77790554301998), 172.95155401729141),),
                 start=(373.58527200115, 440.82832623831166), goal=(100.7325158775734, 149.3870209639009),
                 max_turn=0.3, max_steps=40, start_heading=1.12095502678231)
    assert not plan(s, "pursuit").success
    assert plan(s, "step-optimum", proof_nodes=300_000).details["class"] == "unknown"  # no second cap
    proven = plan(s, "step-optimum")
    assert proven.details["class"] == "infeasible" and proven.details["proof"] == "reachable_set"


def test_bad_options_are_refused():
    from nogo.errors import NogoError
    for kwargs in ({"splits": ()}, {"splits": (0,)}, {"max_depth": 0}, {"max_nodes": -1}, {"proof_nodes": 0},
                   {"steps": 0},
                   {"wrap_work": -1}, {"wrap_work": 2.5}, {"wrap_windows": ()}, {"wrap_windows": (3, 0)},
                   {"wrap_windows": (12,)}, {"wrap_windows": (3.0,)},
                   {"wrap_windows": 5}, {"splits": 4}):
        with pytest.raises(NogoError, match=next(iter(kwargs))):
            StepOptimumConfig(**kwargs)


def test_several_zones():
    s = Scenario(start=(500.0, 450.0), goal=(-450.0, -400.0),
                 zones=(Zone((0.0, 0.0), 180.0), Zone((-300.0, -150.0), 90.0)))
    p = plan(s, "step-optimum", steps=48)
    assert p.success and p.details["steps_lower_bound"] <= p.details["steps"]
    assert p.details["steps_lower_bound"] >= math.ceil((math.dist(s.start, s.goal) - s.goal_radius) / 50 - 1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("heading", [0.0, math.pi / 2, math.pi, -math.pi / 2])
def test_fixed_headings_on_a_coarse_grid(heading):
    s = Scenario()
    xs = np.arange(-500.0, 501.0, 250.0)  # 24 starts: the search from a fixed heading is the slow part, so
    starts = np.array([(x, y) for x in xs for y in xs if math.hypot(x, y) > 245 and math.dist((x, y), s.goal) > 50])
    plans = plan_many(s, starts, "step-optimum", headings=np.full(len(starts), heading), steps=48, max_work=30_000,
                      tries=1)  # a tenth of the box budget, one optimisation: the bounds hold whatever closes
    for p in plans:
        assert p.details["class"] in ("feasible", "infeasible", "unknown")
        if p.success:
            assert p.details["steps_lower_bound"] <= p.details["steps"] == len(p.points) - 1


def test_optimised_turns_close_a_bound_that_pursuit_misses():
    """From (260, 20) facing the goal (beside the zone) pursuit needs 13 steps; the bound is 12, and the
    optimised turns find a judged 12-step path, so the optimum is proven without the box search."""
    s = Scenario(start=(260.0, 20.0))
    assert plan(s, "pursuit").details["steps"] == 13
    p = plan(s, "step-optimum", max_work=1)  # no budget for the box search: the optimisation must do it
    assert p.success and p.details["steps"] == p.details["steps_lower_bound"] == 12
    assert judge_path(s, p.points, stop_at_goal=True).success and len(p.points) == 13
    assert plan(s, "step-optimum", max_work=1, tries=0).details["steps"] >= 12  # without it: no better


def test_the_turn_optimisations_gradients_match_finite_differences():
    """The exact gradients SLSQP gets (the miss and every constraint: zones, bounds) against central
    differences, at random turn sequences near two zones."""
    from nogo.vehicles.step_optimum.turns import _TurnProblem
    s = Scenario(start=(300.0, 250.0), zones=(Zone((0.0, 0.0), 240.0), Zone((-300.0, 150.0), 80.0)))
    problem = _TurnProblem(s)
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(5):
        d = rng.uniform(-s.max_turn, s.max_turn, 14)
        eye = np.eye(d.size) * h
        miss = np.array([(problem.miss(d + e) - problem.miss(d - e)) / (2 * h) for e in eye])
        np.testing.assert_allclose(problem.miss_gradient(d), miss, rtol=1e-5, atol=1e-5)
        clear = np.column_stack([(problem.clear(d + e) - problem.clear(d - e)) / (2 * h) for e in eye])
        np.testing.assert_allclose(problem.clear_jacobian(d), clear, rtol=1e-5, atol=1e-4)


@pytest.mark.slow  # 10 s
def test_the_finest_split_closes_a_bound_the_coarser_ones_leave_open():
    """From (200, 220) heading at the goal the best path found has 17 steps and the bounds give 16; only the
    round with 32 pieces a turn refutes every 16-step sequence (its boxes are narrow enough at the depth its
    node limit allows), so with the rounds 4-16 alone the count stays undecided (the wrap bound, left out
    here, proves it as well: its windows with the first link)."""
    s = Scenario(start=(200.0, 220.0))
    p = plan(s, "step-optimum", wrap_work=0)
    assert p.success and p.details["steps"] == p.details["steps_lower_bound"] == 17
    coarse = plan(s, "step-optimum", splits=(4, 8, 16), wrap_work=0)  # fewer rounds never prove more
    assert coarse.success and coarse.details["steps"] >= 17 and coarse.details["steps_lower_bound"] <= 17
    assert judge_path(s, p.points, stop_at_goal=True).success and len(p.points) == 18


def test_bounds_that_cut_a_zone_raise_the_bound_and_agree_with_the_brute_force():
    """A zone over the top bound between start and goal: the free vehicle's way over it leaves the bounds, so
    the step bound is the box's exact length (20 steps, not the plane's 17), which the reference's path meets
    (proven); from starts round the zone, some near the bounds, the bounds never exceed a judged path or the
    brute force (which keeps to the bounds)."""
    s = Scenario(start=(-400.0, 500.0), goal=(400.0, 500.0), zones=(Zone((0.0, 450.0), 240.0),), max_steps=40)
    plane = dataclasses.replace(s, bounds=((-1e4, 1e4), (-1e4, 1e4)))
    assert steps_lower_bound(s, np.array([s.start]))[0] == 20 and steps_lower_bound(plane, np.array([s.start]))[0] == 17
    p = plan(s, "step-optimum")
    assert p.success and p.details["steps"] == p.details["steps_lower_bound"] == 20
    rng = np.random.default_rng(4)
    starts = []
    while len(starts) < 12:  # left of the zone, some near the top bound; below it
        q = np.array([rng.uniform(-520, -250), rng.uniform(150, 595)]) if len(starts) % 2 else \
            np.array([0.0, 450.0]) \
            + rng.uniform(245, 330) * np.array([math.cos(a := rng.uniform(3.3, 6.1)), math.sin(a)])
        if math.dist(q, (0.0, 450.0)) > 245:
            starts.append(q)
    starts = np.array(starts)
    plans = plan_many(s, starts, "step-optimum", steps=40)
    heads = np.arctan2(s.goal[1] - starts[:, 1], s.goal[0] - starts[:, 0])
    found = 0
    for start, heading, q in zip(starts, heads, plans, strict=False):
        brute = _brute_force(s, start, heading, np.linspace(-s.max_turn, s.max_turn, 5), 4, 40)
        if q.success:  # a judged path in the bounds: the bound is never above it
            assert judge_path(s, q.points).success and q.details["steps_lower_bound"] <= q.details["steps"]
        if q.details["class"] == "infeasible":
            assert brute is None, start
        if brute is not None:
            found += 1
            assert q.details["steps_lower_bound"] <= brute, start
    assert found >= 5


def test_every_cap_of_the_searches_is_bounded_naming_its_field():
    from nogo.errors import NogoError
    from nogo.vehicles.step_optimum.config import WHOLE_RANGES, StepOptimumConfig
    for name, (low, high) in WHOLE_RANGES.items():
        for value in (low - 1, high + 1):
            with pytest.raises(NogoError, match=f"{name} must be a whole number in \\[{low}, {high}\\]"):
                StepOptimumConfig(**{name: value})
        assert getattr(StepOptimumConfig(**{name: high}), name) == high
    with pytest.raises(NogoError, match="splits must name 1 to 16"):
        StepOptimumConfig(splits=tuple(range(1, 30)))
    with pytest.raises(NogoError, match="splits must be a whole number in"):
        StepOptimumConfig(splits=(4, 10**6))
