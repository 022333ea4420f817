import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from conftest import two_zone_row
from nogo.geometry import max_penetration, polyline_length
from nogo.planners import exact_length, exact_lengths, plan
from nogo.result import judge_path
from nogo.scenario import Scenario, Zone
from nogo.shortest.routes import chord_clear


def paper_length_by_hand() -> float:
    r = 240.0
    d_s, d_g = math.hypot(400, 400), math.hypot(200, 400)
    theta = math.acos((400 * -200 + 400 * -400) / (d_s * d_g))
    return math.sqrt(d_s**2 - r**2) + math.sqrt(d_g**2 - r**2) + r * (theta - math.acos(r / d_s) - math.acos(r / d_g))


def test_paper_case(paper):
    p = plan(paper, "exact")
    assert p.success and p.reason == "reached"
    assert abs(p.length - paper_length_by_hand()) < 1e-9
    assert abs(p.length - 1053.497485530) < 1e-8
    assert abs(p.travel_time - 5.26749) < 1e-5
    assert abs(p.times[-1] - p.travel_time) < 1e-12
    assert np.allclose(p.points[0], paper.start) and np.allclose(p.points[-1], paper.goal)


def test_points_are_judged_clear_and_the_polygon_hugs_the_arc(paper):
    p = plan(paper, "exact")
    assert judge_path(paper, p.points, stop_at_goal=False).success
    assert -1e-6 <= -max_penetration(p.points, [[0.0, 0.0]], [240.0]) < 1e-6  # touches, never enters
    assert p.length <= polyline_length(p.points) <= p.length * (1 + 1e-4)
    assert np.all(np.diff(p.times) > 0)


def hull_length(start, goal, center, r, n=4096) -> float:
    """Independent answer: shortest way round the circumscribed n-gon = the shorter chain of the convex hull
    of start, goal and the polygon (valid when the straight line is blocked)."""
    a = np.arange(n) * 2 * np.pi / n
    poly = np.asarray(center) + (r / math.cos(math.pi / n)) * np.column_stack([np.cos(a), np.sin(a)])
    pts = np.vstack([start, goal, poly])
    ring = ConvexHull(pts).vertices
    i, j = list(ring).index(0), list(ring).index(1)
    ring = np.roll(ring, -i)
    j = list(ring).index(1)
    chain1, chain2 = pts[ring[: j + 1]], pts[np.append(ring[j:], ring[0])]
    return min(polyline_length(chain1), polyline_length(chain2))


def test_random_single_zone_cases_against_the_hull_of_a_fine_polygon():
    rng = np.random.default_rng(7)
    n_blocked = 0
    for _ in range(200):
        c, r = rng.uniform(-100, 100, 2), rng.uniform(50, 300)
        start, goal = rng.uniform(-700, 700, 2), rng.uniform(-700, 700, 2)
        if min(np.linalg.norm(start - c), np.linalg.norm(goal - c)) <= r * 1.01:
            continue
        s = Scenario(start=tuple(start), goal=tuple(goal), zones=(Zone(tuple(c), r),),
                     bounds=((-800.0, 800.0), (-800.0, 800.0)))
        p = plan(s, "exact")
        assert p.success
        if p.details["n_arcs"] == 0:
            assert p.length == pytest.approx(np.linalg.norm(start - goal), rel=1e-12)
            continue
        n_blocked += 1
        ref = hull_length(start, goal, c, r)
        assert ref >= p.length - 1e-9
        assert ref == pytest.approx(p.length, rel=2e-6)
    assert n_blocked >= 25


def test_two_zones_in_a_row_known_answer():
    s = two_zone_row()
    t = math.sqrt(700**2 - 100**2)
    expected = 2 * (t + 100 * (math.pi / 2 - math.acos(100 / 700))) + 600
    p = plan(s, "exact")
    assert p.success and p.length == pytest.approx(expected, abs=1e-9)
    assert p.details["n_arcs"] == 2


def test_graph_equals_closed_form_on_one_zone(paper):
    from nogo.shortest.goal_graph import GoalGraph
    from nogo.shortest.visibility import graph_route
    assert graph_route(paper).length == pytest.approx(exact_length(paper), abs=1e-9)
    assert GoalGraph(paper.goal, paper.zones).lengths([paper.start])[0] == pytest.approx(exact_length(paper), abs=1e-9)


@pytest.mark.slow  # about 2 s
def test_the_goal_graph_equals_the_graph_with_the_start_in_it():
    """Several zones, overlapping ones too: joining the start-free graph from each start gives the per-start
    graph's length (the independent construction of visibility.graph_route), and a route of that length."""
    from nogo.shortest.goal_graph import GoalGraph
    from nogo.shortest.routes import route_states
    from nogo.shortest.visibility import graph_route
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(25):
        zones = tuple(Zone((float(x), float(y)), float(r)) for x, y, r in
                      zip(rng.uniform(-400, 400, 4), rng.uniform(-400, 400, 4), rng.uniform(40, 200, 4), strict=False))
        goal = tuple(float(v) for v in rng.uniform(-550, 550, 2))
        if any(math.dist(goal, z.center) <= z.radius for z in zones):
            continue
        graph = GoalGraph(goal, zones)
        pts = np.array([p for p in rng.uniform(-600, 600, (20, 2))
                        if all(math.dist(p, z.center) > z.radius for z in zones)])
        for p, length in zip(pts, graph.lengths(pts), strict=False):
            s = Scenario(start=tuple(p), goal=goal, zones=zones, bounds=((-700.0, 700.0), (-700.0, 700.0)))
            ref = graph_route(s)
            straight = all(chord_clear(p, goal, z.center, z.radius - 1e-6) for z in zones)
            expected = math.dist(p, goal) if straight else (math.inf if ref is None else ref.length)
            assert length == pytest.approx(expected, rel=1e-9, abs=1e-9), (p, goal)
            if math.isfinite(length):
                route = graph.route(p)
                ends, _, _ = route_states(route, np.array([0.0, route.length]))
                assert np.allclose(ends, [p, goal], atol=1e-6)
                assert sum(leg.length for leg in route.legs) == pytest.approx(length, rel=1e-12)
                checked += 1
    assert checked > 200


@pytest.mark.slow
def test_the_goal_graph_among_many_small_zones_equals_the_graph_with_the_start_in_it():
    """Forty zones (the vectorised construction, its dropped nodes and the grid of the point tests at work)
    against the per-start graph."""
    from nogo.shortest.goal_graph import GoalGraph
    from nogo.shortest.visibility import graph_route
    rng = np.random.default_rng(11)
    c, r = rng.uniform(-450, 450, (40, 2)), rng.uniform(10, 60, 40)
    zones = tuple(Zone((float(x), float(y)), float(q)) for (x, y), q in zip(c, r, strict=True))
    goal = (-560.0, -560.0)
    graph = GoalGraph(goal, zones)
    pts = np.array([p for p in rng.uniform(-590, 590, (40, 2))
                    if all(math.dist(p, z.center) > z.radius for z in zones)])
    bounds = ((-700.0, 700.0), (-700.0, 700.0))
    for p, length in zip(pts, graph.lengths(pts), strict=True):
        ref = graph_route(Scenario(start=tuple(p), goal=goal, zones=zones, bounds=bounds))
        straight = all(chord_clear(p, goal, z.center, z.radius - 1e-6) for z in zones)
        assert length == pytest.approx(math.dist(p, goal) if straight else ref.length, rel=1e-9)


def test_a_far_zone_changes_nothing(paper):
    extra = Scenario(zones=(*paper.zones, Zone((550.0, -550.0), 30.0)))
    assert exact_length(extra) == pytest.approx(exact_length(paper), abs=1e-9)


def test_a_third_zone_on_the_bitangent_forces_a_longer_way():
    base = two_zone_row()
    blocked = Scenario(start=base.start, goal=base.goal, bounds=base.bounds,
                       zones=(*base.zones, Zone((0.0, 100.0), 60.0), Zone((0.0, -100.0), 60.0)))
    p = plan(blocked, "exact")
    assert p.success and p.length > exact_length(base) + 1.0
    assert judge_path(blocked, p.points, stop_at_goal=False).success


def test_overlapping_zones_are_gone_round_as_one_blob():
    # two overlapping discs side by side across the line: the path may not slip between them
    s = Scenario(start=(0.0, -500.0), goal=(0.0, 500.0), bounds=((-900.0, 900.0), (-900.0, 900.0)),
                 zones=(Zone((-80.0, 0.0), 150.0), Zone((80.0, 0.0), 150.0)))
    p = plan(s, "exact")
    assert p.success and judge_path(s, p.points, stop_at_goal=False).success
    # the answer goes round the outside of one disc: the shortest way round the union's hull
    one = Scenario(start=s.start, goal=s.goal, bounds=s.bounds, zones=(Zone((80.0, 0.0), 150.0),))
    assert p.length > exact_length(one)
    a = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    blob = np.vstack([np.column_stack([c + 150 / math.cos(np.pi / 20000) * np.cos(a),
                                       150 / math.cos(np.pi / 20000) * np.sin(a)]) for c in (-80.0, 80.0)])
    pts = np.vstack([s.start, s.goal, blob])
    hull = ConvexHull(pts)
    ring = list(np.roll(hull.vertices, -list(hull.vertices).index(0)))
    j = ring.index(1)
    ref = min(polyline_length(pts[ring[: j + 1]]), polyline_length(pts[[*ring[j:], ring[0]]]))
    assert p.length == pytest.approx(ref, rel=1e-6)


def test_a_walled_in_start_is_unreachable():
    ring = tuple(Zone((300 * math.cos(a), 300 * math.sin(a)), 120.0) for a in np.linspace(0, 2 * np.pi, 12,
                                                                                          endpoint=False))
    s = Scenario(start=(0.0, 0.0), goal=(700.0, 0.0), bounds=((-900.0, 900.0), (-900.0, 900.0)), zones=ring)
    p = plan(s, "exact")
    assert not p.success and p.reason == "unreachable"
    assert exact_length(s) == math.inf


def test_vectorised_lengths_equal_one_by_one(paper):
    xs = np.arange(-500.0, 501.0, 100.0)
    starts = np.array([(x, y) for x in xs for y in xs])
    lengths = exact_lengths(paper, starts)
    for s, length in zip(starts, lengths, strict=False):
        if np.linalg.norm(s) <= 240:
            assert np.isnan(length)
        else:
            assert length == pytest.approx(exact_length(paper.with_start(*s)), abs=1e-9)


def test_vectorised_lengths_with_several_zones():
    s = two_zone_row()
    starts = np.array([[-1000.0, 0.0], [-300.0, 0.0], [0.0, 800.0]])
    got = exact_lengths(s, starts)
    assert got[0] == pytest.approx(exact_length(s)) and np.isnan(got[1])
    assert got[2] == pytest.approx(exact_length(s.with_start(0.0, 800.0)))


coord = st.floats(-600, 600, allow_nan=False)


def free_scenario(x, y):
    assume(math.hypot(x, y) > 241)
    return Scenario().with_start(x, y)


@settings(max_examples=60, deadline=None)
@given(coord, coord, coord, coord)
def test_symmetric_and_no_shorter_than_the_straight_line(x1, y1, x2, y2):
    a, b = free_scenario(x1, y1), free_scenario(x2, y2)
    forward = exact_length(Scenario(start=a.start, goal=b.start))
    backward = exact_length(Scenario(start=b.start, goal=a.start))
    assert forward == pytest.approx(backward, rel=1e-12, abs=1e-9)
    assert forward >= math.dist(a.start, b.start) - 1e-9


@settings(max_examples=60, deadline=None)
@given(coord, coord, coord, coord)
def test_triangle_inequality(x1, y1, xm, ym):
    s = free_scenario(x1, y1)
    m = free_scenario(xm, ym).start
    via = exact_length(Scenario(start=s.start, goal=m)) + exact_length(Scenario(start=m, goal=s.goal))
    assert exact_length(s) <= via + 1e-9


@settings(max_examples=40, deadline=None)
@given(coord, coord)
def test_every_path_is_clear_and_ends_at_the_goal(x, y):
    s = free_scenario(x, y)
    p = plan(s, "exact")
    assert p.success
    assert judge_path(s, p.points, stop_at_goal=False).success
    assert np.allclose(p.points[-1], s.goal)


def polygon_graph_length(s: Scenario, n: int = 200) -> float:
    """Independent answer for several zones: Dijkstra over start, goal and the corners of each zone's
    circumscribed n-gon that lie in the bounds, joined where the segment enters no zone (a segment between
    points of the box stays in it). An upper bound that tends to the optimum."""
    from scipy.sparse.csgraph import dijkstra

    from nogo.geometry import first_disc_entry
    a = np.arange(n) * 2 * np.pi / n
    ring = np.column_stack([np.cos(a), np.sin(a)]) / math.cos(math.pi / n)
    corners = np.vstack([np.asarray(z.center) + z.radius * (1 + 1e-9) * ring for z in s.zones])
    (x0, x1), (y0, y1) = s.bounds
    corners = corners[(corners[:, 0] >= x0) & (corners[:, 0] <= x1) & (corners[:, 1] >= y0) & (corners[:, 1] <= y1)]
    pts = np.vstack([s.start, s.goal, corners])
    i, j = np.triu_indices(len(pts), 1)
    centers = np.array([z.center for z in s.zones])
    radii = np.array([z.radius for z in s.zones])
    clear = ~np.isfinite(first_disc_entry(pts[i], pts[j], centers, radii - 1e-7)).any(axis=1)
    w = np.zeros((len(pts), len(pts)))
    w[i[clear], j[clear]] = np.linalg.norm(pts[i[clear]] - pts[j[clear]], axis=1)
    return float(dijkstra(w, directed=False, indices=0)[1])


def test_random_several_zone_cases_against_a_polygon_visibility_graph():
    rng = np.random.default_rng(3)
    checked = 0
    while checked < 8:
        zones = tuple(Zone(tuple(rng.uniform(-300, 300, 2)), float(rng.uniform(60, 160))) for _ in range(3))
        start, goal = tuple(rng.uniform(-700, 700, 2)), tuple(rng.uniform(-700, 700, 2))
        try:
            s = Scenario(start=start, goal=goal, zones=zones, bounds=((-800.0, 800.0), (-800.0, 800.0)))
        except ValueError:
            continue
        p = plan(s, "exact")
        ref = polygon_graph_length(s)
        if not math.isfinite(ref):
            assert p.reason == "unreachable"
            continue
        assert p.success and judge_path(s, p.points, stop_at_goal=False).success
        assert p.length <= ref + 1e-6
        assert ref == pytest.approx(p.length, rel=2e-4)
        checked += 1


def test_zones_cut_by_the_bounds_against_a_polygon_visibility_graph():
    """Zones that reach beyond the bounds: the exact path keeps to them (the other way round a zone where
    the plane's shortest would leave them), as the independent polygon graph of the box finds, one zone and
    several; a start walled in by zones and bounds is unreachable for both."""
    rng = np.random.default_rng(5)
    box = ((-400.0, 400.0), (-400.0, 400.0))
    checked = cut = 0
    while checked < 16:
        n = 1 + checked % 3  # the first zone on the top side, between start and goal near it
        cy = float(rng.uniform(250, 370))  # start and goal above its centre: the plane's way is over the top
        zones = (Zone((float(rng.uniform(-100, 100)), cy), float(rng.uniform(150, 220))),)
        zones += tuple(Zone(tuple(rng.uniform(-400, 400, 2)), float(rng.uniform(60, 150))) for _ in range(n - 1))
        start = (float(rng.uniform(-395, -300)), float(rng.uniform(cy, 395)))
        goal = (float(rng.uniform(300, 395)), float(rng.uniform(cy, 395)))
        try:
            s = Scenario(start=start, goal=goal, zones=zones, bounds=box)
        except ValueError:
            continue
        p = plan(s, "exact")
        ref = polygon_graph_length(s, 400)
        if not math.isfinite(ref):
            assert p.reason == "unreachable" and exact_lengths(s, np.array([start]))[0] == math.inf
            continue
        plane = Scenario(start=start, goal=goal, zones=zones, bounds=((-2000.0, 2000.0), (-2000.0, 2000.0)))
        cut += exact_length(s) > exact_length(plane) + 1e-6
        assert p.success and judge_path(s, p.points, stop_at_goal=False).success
        assert p.length <= ref + 1e-6
        assert ref == pytest.approx(p.length, rel=2e-4)
        assert exact_length(s) == pytest.approx(p.length, rel=1e-12)
        assert exact_lengths(s, np.array([start]))[0] == pytest.approx(p.length, rel=1e-12)
        checked += 1
    assert cut >= 12  # the bounds made a difference on most
    wall = Scenario(start=(0.0, 500.0), goal=(0.0, -500.0),
                    zones=tuple(Zone((x, 0.0), 220.0) for x in (-400.0, 0.0, 400.0)))
    assert not math.isfinite(polygon_graph_length(wall)) and plan(wall, "exact").reason == "unreachable"
    assert exact_length(wall) == math.inf


def test_a_zone_over_the_top_bound_is_gone_round_below():
    """The plane's shortest path goes over the zone, out of the bounds; the exact path goes under it: the
    tangents and the arc of the other side (the complement of the angle the plane's path turns through); the
    PS planner agrees (tests/test_ps.py)."""
    s = Scenario(start=(-400.0, 500.0), goal=(400.0, 500.0), zones=(Zone((0.0, 450.0), 240.0),))
    d, r = math.hypot(400, 50), 240.0
    over = 2 * math.atan2(50, 400) + math.pi - 2 * math.atan2(50, 400)  # the angle start-centre-goal, above
    under = 2 * math.pi - (math.pi - 2 * math.atan2(50, 400))
    assert over > 0
    expected = 2 * math.sqrt(d * d - r * r) + r * (under - 2 * math.acos(r / d))
    p = plan(s, "exact")
    assert p.success and p.length == pytest.approx(expected, rel=1e-12)
    assert p.points[:, 1].min() < 450 - r + 1  # below the zone
    assert exact_lengths(s, np.array([s.start]))[0] == pytest.approx(expected, rel=1e-12)
