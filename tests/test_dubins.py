"""The turn-limited exact planner (nogo.shortest.dubins) against independent answers: numerical root finding
for CS and CC without zones, the free exact planner where the start heading needs no turn, the geometry of
its own routes (continuity, heading, curvature, clearance), and random judged paths that it must never beat."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import nogo
from conftest import random_free_poses
from nogo.errors import ScenarioError
from nogo.scenario import Scenario, Zone, builtin_scenario, point_is_free, with_start_unchecked
from nogo.shortest.dubins import turn_limited_route
from nogo.shortest.goal_graph import first_leg_headings
from nogo.shortest.oracle import free_route
from nogo.shortest.routes import chord_clear, route_states

RHO = 50 / (2 * math.sin(math.radians(15)))
FAR = (Zone((1e5, 1e5), 100.0),)  # a zone nowhere near: the plane is open
BIG = ((-2e5, 2e5), (-2e5, 2e5))


def open_plane(start, goal, goal_radius=50.0) -> Scenario:
    return Scenario(start=start, goal=goal, zones=FAR, bounds=BIG, goal_radius=goal_radius)


def dubins_by_roots(start, heading, goal, rho) -> float:
    """Shortest CS or CC to a point with free final heading, by scanning the first arc for the roots of 'the
    goal lies on the tangent ray' (CS) and 'the goal lies on the opposite circle' (CC), refined by bisection."""
    best = math.inf
    p0, g = np.asarray(start, float), np.asarray(goal, float)
    grid = np.linspace(0, 2 * math.pi, 20001)
    for o in (1.0, -1.0):
        c = p0 + o * rho * np.array([-math.sin(heading), math.cos(heading)])
        a0 = math.atan2(*(p0 - c)[::-1])

        def pose(a):  # a scalar or an array of arc angles; coordinates along the first axis
            a = np.asarray(a, dtype=float)
            ang = a0 + o * a
            return c.reshape((2,) + (1,) * a.ndim) + rho * np.array([np.cos(ang), np.sin(ang)]), heading + o * a

        def cs(a):
            p, h = pose(a)
            u, w = np.array([np.cos(h), np.sin(h)]), g.reshape(p.shape[:1] + (1,) * (p.ndim - 1)) - p
            return u[0] * w[1] - u[1] * w[0], (u * w).sum(axis=0)

        def cc(a):
            p, h = pose(a)
            c2 = p - o * rho * np.array([-np.sin(h), np.cos(h)])
            return np.linalg.norm(g.reshape(p.shape[:1] + (1,) * (p.ndim - 1)) - c2, axis=0) - rho, c2, p

        for kind, f in (("cs", lambda a: cs(a)[0]), ("cc", lambda a: cc(a)[0])):
            vals = f(grid)  # the scan, vectorised; the bisection below evaluates one angle at a time
            for k in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0):
                lo, hi = grid[k], grid[k + 1]
                for _ in range(80):
                    mid = (lo + hi) / 2
                    lo, hi = (lo, mid) if np.sign(f(lo)) * np.sign(f(mid)) <= 0 else (mid, hi)
                a = (lo + hi) / 2
                if kind == "cs":
                    cross, along = cs(a)
                    if abs(cross) < 1e-6 and along > 0:
                        best = min(best, rho * a + along)
                else:
                    err, c2, p = cc(a)
                    if abs(err) < 1e-6:
                        a2 = (-o * (math.atan2(*(g - c2)[::-1]) - math.atan2(*(p - c2)[::-1]))) % (2 * math.pi)
                        best = min(best, rho * (a + a2))
    return best


def check_route(scenario, route, heading, rho):
    """A route is a turn-limited path: starts at the start with the heading, continuous in position and
    heading, curvature at most 1 / rho, clear of every zone, and as long as it says."""
    s = np.linspace(0, route.length, 20001)
    pos, tan, curv = route_states(route, s)
    assert np.allclose(pos[0], scenario.start, atol=1e-9)
    assert np.allclose(tan[0], [math.cos(heading), math.sin(heading)], atol=1e-9)
    step = route.length / 20000
    assert np.abs(np.diff(pos, axis=0)).max() <= step * (1 + 1e-6) + 1e-9
    assert np.linalg.norm(np.diff(tan, axis=0), axis=1).max() <= step / rho * (1 + 1e-6) + 1e-9
    assert np.linalg.norm(curv, axis=1).max() * rho <= 1 + 1e-9
    for z in scenario.zones:
        assert (np.linalg.norm(pos - np.asarray(z.center), axis=1) - z.radius).min() >= -1e-6
    assert abs(np.linalg.norm(np.diff(pos, axis=0), axis=1).sum() - route.length) < 1e-6 * route.length + 1e-9


@pytest.mark.parametrize("seed", range(12))
def test_open_plane_matches_the_roots_of_cs_and_cc(seed):
    rng = np.random.default_rng(seed)
    goal = (0.0, 0.0)
    r = rng.uniform(0.2, 4.0) * RHO  # inside the turning circles (CC) as well as far away (CS)
    ang = rng.uniform(-math.pi, math.pi)
    start = (r * math.cos(ang), r * math.sin(ang))
    heading = float(rng.uniform(-math.pi, math.pi))
    s = with_start_unchecked(open_plane(start, goal), start, heading)
    route, exact = turn_limited_route(s, heading, "goal")
    assert exact
    check_route(s, route, heading, RHO)
    assert np.allclose(route_states(route, [route.length])[0][0], goal, atol=1e-7)
    assert route.length == pytest.approx(dubins_by_roots(start, heading, goal, RHO), rel=1e-7, abs=1e-7)


def turn_limited_by_tangency(start, heading, goal, radius, rho):
    """Turn at the limit until the heading is tangent to the zone (centre 0), follow the zone, leave it along
    the tangent to the goal: the length of the shorter side, from circle geometry and a root alone."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    best = math.inf
    for side in (1.0, -1.0):  # turn left (the zone then on the right, followed clockwise), or right
        normal = heading + side * math.pi / 2
        centre = start + rho * np.array([math.cos(normal), math.sin(normal)])
        def state(a):
            h = heading + side * a
            return centre - rho * np.array([math.cos(h + side * math.pi / 2), math.sin(h + side * math.pi / 2)]), h
        def miss(a):
            p, h = state(a)
            u = np.array([math.cos(h), math.sin(h)])
            return (u[0] * -p[1] - u[1] * -p[0]) + side * radius  # the origin at distance radius, on the far side
        grid = np.linspace(0.0, 2 * math.pi, 2001)
        values = [miss(a) for a in grid]
        roots = [brentq(miss, grid[i], grid[i + 1], xtol=1e-15) for i in range(len(grid) - 1)
                 if values[i] * values[i + 1] < 0]
        for a in roots:
            p, h = state(a)
            u = np.array([math.cos(h), math.sin(h)])
            straight = -p @ u
            if straight <= 0:
                continue
            t = p + straight * u
            theta_t = math.atan2(t[1], t[0])
            d = np.linalg.norm(goal)
            for sign in (1.0, -1.0):
                theta_g = math.atan2(goal[1], goal[0]) + sign * math.acos(radius / d)
                g_t = radius * np.array([math.cos(theta_g), math.sin(theta_g)])
                velocity = -side * np.array([-math.sin(theta_g), math.cos(theta_g)])
                leg = goal - g_t
                if leg @ velocity < 0.999999 * np.linalg.norm(leg):
                    continue
                arc = ((theta_t - theta_g) * side) % (2 * math.pi)
                best = min(best, rho * a + straight + radius * arc + np.linalg.norm(leg))
            break
    return best


@pytest.mark.parametrize("start", [(400.0, 400.0), (450.0, 300.0), (300.0, 480.0), (-100.0, 480.0)])
def test_a_path_round_the_zone_against_circle_geometry(paper, start):
    """Headed at the goal with the zone in the way: the turn, the tangent, the zone's arc and the last tangent,
    found from circle geometry and one root (independent of the planner's families and graph)."""
    heading = math.atan2(paper.goal[1] - start[1], paper.goal[0] - start[0])
    s = with_start_unchecked(paper, start, heading)
    route, exact = turn_limited_route(s, heading, "goal")
    assert exact and route.length == pytest.approx(turn_limited_by_tangency(start, heading, paper.goal, 240.0, RHO),
                                                   abs=1e-7)


def test_paper_case_and_its_neighbourhood(paper):
    heading = math.atan2(-800, -600)  # at the goal
    route, exact = turn_limited_route(paper, heading, "goal")
    check_route(paper, route, heading, RHO)
    assert route.length == pytest.approx(turn_limited_by_tangency(paper.start, heading, paper.goal, 240.0, RHO),
                                         abs=1e-7)  # 1053.9325562849
    near, exact = turn_limited_route(paper, heading, "neighbourhood")
    assert exact and near.length == pytest.approx(route.length - 50.0, abs=1e-9)  # last leg straight, >= r
    free = nogo.plan(paper, "exact")
    assert route.length > free.length + 0.4  # the turn costs: 0.435


@pytest.mark.parametrize("name", ["paper", "separate", "goal_behind", "narrow_gap"])
def test_no_turn_needed_gives_the_free_length(name):
    """Heading along the free shortest path's first leg, the turn-limited path is the free one (every zone
    is at least as wide as the turn), so the lengths agree: this exercises the directed graph as well."""
    s = builtin_scenario(name)
    rng = np.random.default_rng(1)
    (x0, x1), (y0, y1) = s.bounds
    starts = [p for p in rng.uniform([x0, y0], [x1, y1], size=(60, 2)) if point_is_free(s, tuple(p))][:25]
    headings = first_leg_headings(s, np.array(starts))
    free = nogo.plan_many(s, starts, "exact")
    for p, h, f in zip(starts, headings, free, strict=False):
        sc = with_start_unchecked(s, p, h)
        route, _ = turn_limited_route(sc, float(h), "goal")
        assert route is not None and route.length == pytest.approx(f.length, rel=1e-9, abs=1e-6)


def test_random_poses_among_zones_are_turn_limited_paths():
    s = dataclasses.replace(builtin_scenario("three_zones"), turn_radius=80.0)
    for _, h, sc in random_free_poses(s, seed=2, n=40, half_width=600):
        for to in ("goal", "neighbourhood"):
            route, _ = turn_limited_route(sc, h, to)
            if route is not None:
                check_route(sc, route, h, 80.0)
                end = route_states(route, [route.length])[0][0]
                assert math.dist(end, s.goal) <= (1e-7 if to == "goal" else s.goal_radius + 1e-7)


def random_turn_limited_path(s, rng, rho):
    """Arc, straight, arc, then straight to the goal (the last arc's length found by bisection so that the
    goal lies exactly ahead): a turn-limited path built without the planner, with its start heading and
    length; None when it does not keep 0.01 clear of the zones."""
    h = float(rng.uniform(-math.pi, math.pi))
    h_start, p, length = h, np.asarray(s.start, float), 0.0
    pts = [p]
    o1, o2 = rng.choice([-1.0, 1.0], 2)
    for o, a in ((o1, rng.uniform(0, math.pi)), (0.0, rng.uniform(0, 400))):
        for _ in range(400):
            if o == 0:
                p = p + a / 400 * np.array([math.cos(h), math.sin(h)])
                length += a / 400
            else:  # the chord of a step of a / 400 round the turning circle
                h += o * a / 400
                p = p + 2 * rho * math.sin(a / 800) * np.array([math.cos(h - o * a / 800), math.sin(h - o * a / 800)])
                length += rho * a / 400
            pts.append(p)
    g = np.asarray(s.goal, float)
    c = p + o2 * rho * np.array([-math.sin(h), math.cos(h)])

    def end(b):
        q = c - o2 * rho * np.array([-math.sin(h + o2 * b), math.cos(h + o2 * b)])
        u = np.array([math.cos(h + o2 * b), math.sin(h + o2 * b)])
        return q, u[0] * (g - q)[1] - u[1] * (g - q)[0], float(u @ (g - q))

    grid = np.linspace(0, 2 * math.pi, 2001)
    vals = [end(b)[1] for b in grid]
    for k in range(len(grid) - 1):
        if np.sign(vals[k]) * np.sign(vals[k + 1]) <= 0 and end(grid[k])[2] > 0:
            lo, hi = grid[k], grid[k + 1]
            for _ in range(80):
                mid = (lo + hi) / 2
                lo, hi = (lo, mid) if np.sign(end(lo)[1]) * np.sign(end(mid)[1]) <= 0 else (mid, hi)
            b = (lo + hi) / 2
            q, _, along = end(b)
            arc = np.array([c - o2 * rho * np.array([-math.sin(h + o2 * t), math.cos(h + o2 * t)])
                            for t in np.linspace(0, b, 400)[1:]])
            poly = np.vstack([pts, arc])
            for z in s.zones:  # dense vertices 0.01 clear: the true arcs and short chords are clear too
                if (np.linalg.norm(poly - np.asarray(z.center), axis=1) < z.radius + 0.01).any() \
                        or not chord_clear(tuple(q), tuple(g), z.center, z.radius):
                    return None
            return h_start, length + rho * b + along
    return None


@pytest.mark.slow  # about 5 s
def test_never_longer_than_a_random_judged_path():
    s = builtin_scenario("paper")
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(300):
        made = random_turn_limited_path(s, rng, RHO)
        if made is None:
            continue
        h, length = made
        route, _ = turn_limited_route(with_start_unchecked(s, s.start, h), h, "goal")
        assert route is not None and route.length <= length + 1e-6
        found += 1
    assert found >= 20


def test_a_turn_wider_than_a_zone_is_refused_naming_both_fields():
    s = builtin_scenario("three_zones")  # zones[2].radius = 90 < 96.6
    with pytest.raises(ScenarioError, match=r"turn_radius.*zones\[2\]\.radius"):
        nogo.plan(s, "exact", vehicle="turn-limited")
    assert nogo.plan(dataclasses.replace(s, turn_radius=90.0), "exact", vehicle="turn-limited").success


def test_turn_radius_is_validated_and_defaults_to_the_step_vehicles_circle():
    assert builtin_scenario("paper").turning_radius == pytest.approx(RHO, rel=1e-15)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ScenarioError, match="turn_radius"):
            Scenario(turn_radius=bad)
    assert "turn_radius" not in Scenario().to_dict() and Scenario(turn_radius=50.0).to_dict()["turn_radius"] == 50.0


def test_walled_in_turn_is_unreachable():
    """Heading straight at a zone from just outside it: every turn enters it; the plan fails, unreachable."""
    s = Scenario(start=(0.0, 250.0), start_heading=-math.pi / 2)
    p = nogo.plan(s, "exact", vehicle="turn-limited")
    assert not p.success and p.reason == "unreachable"
    assert nogo.plan(dataclasses.replace(s, start_heading=0.0), "exact", vehicle="turn-limited").success


def test_free_route_to_the_neighbourhood_is_the_cut_goal_route(paper):
    route, exact = free_route(paper, to="neighbourhood")
    assert exact and route.length == pytest.approx(nogo.plan(paper, "exact").length - 50.0, abs=1e-9)


def test_bounds_that_the_planes_path_would_leave():
    """A zone over the top bound between start and goal: the plane's turn-limited path goes over it, out of
    the bounds; the answer goes under it, keeps to them (judged) and is not claimed the shortest (the
    turn-limited PS finds the same length, tests/test_ps.py). Where the plane's path keeps to
    the bounds it is the answer and proven; walled in by zones and bounds, none exists."""
    from nogo.shortest.visibility import route_in_box
    s = Scenario(start=(-400.0, 500.0), goal=(400.0, 500.0), zones=(Zone((0.0, 450.0), 240.0),), start_heading=0.0)
    plane, plane_exact = turn_limited_route(dataclasses.replace(s, bounds=((-1e4, 1e4), (-1e4, 1e4))), 0.0)
    assert plane_exact and not route_in_box(plane, s.bounds)
    route, exact = turn_limited_route(s, 0.0)
    assert not exact and route_in_box(route, s.bounds) and route.length > plane.length
    p = nogo.plan(s, "exact", vehicle="turn-limited")
    assert p.success and not p.details["exact"] and p.length == pytest.approx(route.length, rel=1e-12)
    low = dataclasses.replace(s, start=(-400.0, 300.0), goal=(400.0, 300.0))  # the plane's way is under it
    route, exact = turn_limited_route(low, 0.0)
    assert exact and route.length == pytest.approx(turn_limited_route(dataclasses.replace(
        low, bounds=((-1e4, 1e4), (-1e4, 1e4))), 0.0)[0].length, rel=1e-12)
    wall = Scenario(start=(0.0, 500.0), goal=(0.0, -500.0), start_heading=0.0,
                    zones=tuple(Zone((x, 0.0), 220.0) for x in (-400.0, 0.0, 400.0)))
    assert turn_limited_route(wall, 0.0) == (None, True)
    assert nogo.plan(wall, "exact", vehicle="turn-limited").reason == "unreachable"


def _random_path_near_a_side(rng, side: int, rho: float):
    """A turn-limited path built without the planner from a pose near side ``side`` of the paper's bounds:
    arc, straight, arc, straight, each at random, sampled finely; its end becomes the goal. Returns (start,
    heading, goal, length, points)."""
    lo, hi = -600.0, 600.0
    along, inward = rng.uniform(lo + 20, hi - 20), rng.uniform(5, 150)
    start = [(hi - inward, along), (along, hi - inward), (lo + inward, along), (along, lo + inward)][side]
    h = float(rng.uniform(-math.pi, math.pi))
    heading, p, length, pts = h, np.asarray(start, float), 0.0, [np.asarray(start, float)]
    for o, a in ((rng.choice([-1.0, 1.0]), rng.uniform(0, 1.5 * math.pi)), (0.0, rng.uniform(0, 300)),
                 (rng.choice([-1.0, 1.0]), rng.uniform(0, 1.5 * math.pi)), (0.0, rng.uniform(0, 200))):
        for _ in range(300):
            if o == 0:
                p = p + a / 300 * np.array([math.cos(h), math.sin(h)])
                length += a / 300
            else:
                h += o * a / 300
                p = p + 2 * rho * math.sin(a / 600) * np.array([math.cos(h - o * a / 600), math.sin(h - o * a / 600)])
                length += rho * a / 300
            pts.append(p)
    return start, heading, (float(p[0]), float(p[1])), length, np.array(pts)


def test_near_every_side_of_the_bounds_exact_is_claimed_only_for_a_judged_path_and_is_never_beaten():
    """Poses near each side of the bounds (the goal often inside the start's turning circle): where the
    turn-limited planner says exact, the judge accepts its path, a turn-limited path built at random that keeps
    to the box is never shorter (a brute force), and the turn-limited PS finds none shorter; where it does not,
    its path (if any) still keeps to the box."""
    from nogo.planners.base import available
    from nogo.result import judge_path
    paper = builtin_scenario("paper")
    rho = paper.turning_radius
    rng = np.random.default_rng(17)
    claimed = unclaimed = 0
    for k in range(160):
        start, heading, goal, length, pts = _random_path_near_a_side(rng, k % 4, rho)
        s = dataclasses.replace(paper, start=start, goal=goal, start_heading=heading) \
            if point_is_free(paper, goal) and point_is_free(paper, start) else None
        if s is None or math.dist(start, goal) <= s.goal_radius:
            continue
        if not judge_path(s, pts).success:  # the random path leaves the box or enters the zone
            continue
        p = nogo.plan(s, "exact", vehicle="turn-limited")
        if p.details.get("exact"):
            assert p.success, (start, heading, goal, p.reason)
            assert p.length <= length + 1e-6, (start, heading, goal)
            claimed += 1
            if claimed % 8 == 0 and available("casadi"):
                ps = nogo.plan(s, "ps", vehicle="turn-limited", speed="fixed")
                assert not ps.success or ps.length >= p.length * (1 - 1e-6)
        else:
            assert p.success or p.reason == "unknown", p.reason
            unclaimed += 1
    assert claimed >= 30 and unclaimed >= 1, (claimed, unclaimed)


def test_a_goal_inside_the_turning_circle_next_to_a_side_is_not_claimed_exact():
    """The plane's path (a loop out of the box) is not the answer: the planner says so, keeps to the box
    with a turn, a straight and a turn onto the goal, and the reference is labelled not proven."""
    from nogo.reference import own_reference
    s = dataclasses.replace(builtin_scenario("paper"), start=(500.0, 500.0), goal=(520.0, 450.0), start_heading=0.0)
    p = nogo.plan(s, "exact", vehicle="turn-limited")
    assert p.success and not p.details["exact"] and p.length < 700
    ref = own_reference(s, "exact", {"vehicle": "turn-limited"})[0]
    assert not ref.proven and ref.length == pytest.approx(p.length) and "not proven" in ref.label
