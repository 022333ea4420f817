import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("casadi")

from conftest import BELOW_OPTIMUM, random_free_poses
from nogo.errors import NogoError, ScenarioError
from nogo.planners import exact_length, plan
from nogo.planners.path_options import PathOptions
from nogo.planners.ps.config import PSConfig
from nogo.planners.ps.guess import guess_on_mesh, initial_guesses, initial_mesh, mesh_legs, node_route
from nogo.planners.ps.lgl import lgl_diff_matrix
from nogo.planners.ps.planner import PSPlanner
from nogo.planners.ps.solve import solve
from nogo.planners.ps.transcription import interval_rows
from nogo.planners.ps.verify import refine
from nogo.result import judge_path, path_plan
from nogo.scenario import Scenario, Zone, builtin_scenario, with_start_unchecked
from nogo.solvers.base import CONVERGED


def gap(p, scenario) -> float:
    return p.travel_time / (exact_length(scenario) / scenario.speed) - 1


@pytest.mark.parametrize("speed", ["fixed", "max"])
def test_paper_case_within_a_tenth_of_a_percent(paper, speed):
    p = plan(paper, "ps", speed=speed)
    assert p.success and p.reason == "reached"
    assert 0 <= gap(p, paper) < 1e-3
    assert p.details["status"] in CONVERGED and p.details["penetration"] < 0
    assert judge_path(paper, p.points, stop_at_goal=False).success
    assert np.allclose(p.points[0], paper.start) and np.allclose(p.points[-1], paper.goal)
    if speed == "fixed":
        lo, hi = p.details["speed_range"]
        assert lo == pytest.approx(200.0, rel=1e-6) and hi == pytest.approx(200.0, rel=1e-6)
        assert p.length == pytest.approx(p.travel_time * 200.0, rel=1e-6)


def random_scenarios(n_zones: int, count: int, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        zones = tuple(Zone(tuple(rng.uniform(-250, 250, 2)), float(rng.uniform(80, 200))) for _ in range(n_zones))
        try:
            s = Scenario(start=tuple(rng.uniform(-550, 550, 2)), goal=tuple(rng.uniform(-550, 550, 2)), zones=zones)
        except ValueError:
            continue
        if math.isfinite(exact_length(s)) and plan(s, "exact").success:
            out.append(s)
    return out


@pytest.mark.parametrize("scenario", random_scenarios(1, 4, 11) + random_scenarios(2, 3, 12),
                         ids=lambda s: f"{len(s.zones)}zones")
def test_random_scenarios_within_half_a_percent(scenario):
    p = plan(scenario, "ps")
    assert p.success, p.reason
    assert -1e-6 <= gap(p, scenario) < 5e-3
    assert judge_path(scenario, p.points, stop_at_goal=False).success


def test_a_path_cutting_between_nodes_is_caught_and_refined(paper):
    # a straight guess with its mesh along itself keeps the one interval asked for (on the exact route's mesh
    # every guess gets one interval per leg of the route)
    coarse = plan(paper, "ps", n_intervals=1, n_nodes=5, max_refinements=0, speed="max", init="straight",
                  mesh="guess")
    assert not coarse.success and coarse.reason == "entered_zone"
    assert coarse.details["status"] == "Solve_Succeeded"  # IPOPT is satisfied: only the check catches it
    assert coarse.details["penetration"] > 1.0
    refined = plan(paper, "ps", n_intervals=1, n_nodes=5, max_refinements=4, speed="max", init="straight",
                   mesh="guess")
    assert refined.success and refined.details["refinements"] >= 1
    assert refined.details["mesh"]["n_intervals"] > 1 and refined.details["penetration"] < 0
    assert gap(refined, paper) < 1e-3


def stop_at_the_acceptable_level(monkeypatch) -> None:
    """IPOPT told to stop at its first acceptable iterate on a solve without a solution's multipliers (the
    planner's first solves), as it does by itself from some starts on some machines (from (-480, 400) on an
    earlier one); the solvers built before it are dropped (the caller drops those built with it)."""
    import nogo.solvers.ipopt as ipopt
    from nogo.planners.ps.solve import nlp_solver

    own = ipopt.ipopt_options

    def early(options):
        opts = own(options)
        if not options.warm_multipliers:
            opts.update(acceptable_iter=1, acceptable_tol=1e-2, acceptable_constr_viol_tol=1e-4)
        return opts

    monkeypatch.setattr(ipopt, "ipopt_options", early)
    nlp_solver.cache_clear()


@pytest.mark.parametrize("init", ["exact", "straight"])
def test_a_solve_stopped_at_the_acceptable_level_is_continued(monkeypatch, init):
    """A first solve that stops at IPOPT's acceptable level (short of its tolerance: from (-280, 380) it once
    stopped there 0.08 % above the exact optimum) is continued from its point with its multipliers, and the
    planner returns the answer of a solve that was not stopped."""
    from nogo.planners.ps.solve import nlp_solver

    s = Scenario()
    reference = plan(s, "ps", init=init)
    try:
        stop_at_the_acceptable_level(monkeypatch)
        p = plan(s, "ps", init=init)
    finally:
        monkeypatch.undo()
        nlp_solver.cache_clear()
    statuses = [phase["status"] for phase in p.details["phases"]]
    assert statuses[0] == "Solved_To_Acceptable_Level"  # else this test no longer tests the continuation
    assert p.success and p.details["status"] == "Solve_Succeeded" and len(statuses) == 2
    assert abs(p.length / reference.length - 1) < 1e-6 and 0 <= p.length / exact_length(s) - 1 < 2e-4


@pytest.mark.slow  # 5-8 s: every phase runs to its 1 s clock
def test_an_impossible_problem_is_a_failed_result():
    # a wall of two overlapping zones across the whole width of the bounds: no way through
    s = Scenario(start=(0.0, 500.0), goal=(0.0, -500.0),
                 zones=(Zone((-300.0, 0.0), 320.0), Zone((300.0, 0.0), 320.0)))
    p = plan(s, "ps", init="straight", max_seconds=1.0)  # IPOPT's clock, not the test's, ends a hopeless solve
    assert not p.success and p.reason.startswith("solver_failed: ")
    assert p.details["status"] in p.reason


def test_iteration_limit_is_a_failed_result(paper):
    p = plan(paper, "ps", max_iter=1, init="straight")
    assert not p.success and p.reason == "solver_failed: Maximum_Iterations_Exceeded"


@pytest.mark.parametrize("start", [(440.0, 20.0), (380.0, 40.0), (240.0, -120.0)])
def test_every_guess_gets_the_routes_mesh_and_so_the_same_optimum(start):
    """By default (``mesh="route"``) the first mesh has its interval boundaries at the exact route's tangent
    points whatever the guess, so the straight guess solves the exact guess's NLP from another point and
    reaches the same optimum (within the solver's tolerance); with the mesh along the straight guess itself
    (uniform: an interval holds the jump in curvature where the path meets the zone) the NLP is another one,
    whose optimum is longer (from these starts by 4e-6 to 2e-5)."""
    s = Scenario().with_start(*start)
    exact, straight = plan(s, "ps"), plan(s, "ps", init="straight")
    uniform = plan(s, "ps", init="straight", mesh="guess")
    assert exact.success and straight.success and uniform.success
    assert exact.details["refinements"] == straight.details["refinements"] == 0
    mesh = [p.details["mesh"]["fractions"] for p in (exact, straight, uniform)]
    assert mesh[0] == mesh[1] and mesh[2][:2] == [0.0, 0.25]  # the route's mesh, and a uniform one
    assert abs(straight.travel_time / exact.travel_time - 1) < 5e-7
    assert uniform.travel_time / exact.travel_time - 1 > 2e-6


def test_straight_guess_does_not_take_the_long_way():
    for start in [(440.0, 380.0), (-100.0, 450.0), (150.0, 500.0)]:
        s = Scenario().with_start(*start)
        p = plan(s, "ps", init="straight")
        assert p.success and gap(p, s) < 5e-3, start
        assert "each side" in p.details["init"] and p.details["n_guesses"] == 2


def test_any_plan_is_an_initial_guess(paper):
    rough = plan(paper.with_start(400.0, 400.0), "exact")
    p = PSPlanner(init=rough, speed="max").plan(paper)
    assert p.success and gap(p, paper) < 1e-3 and p.details["init"].startswith("plan (exact)")


def test_fixed_start_heading_is_kept(paper):
    s = Scenario(start_heading=0.0)
    p = plan(s, "ps")
    assert p.success and p.details["initial_heading"] == pytest.approx(0.0, abs=1e-9)
    assert p.travel_time > exact_length(s) / s.speed  # turning from due east costs time
    free = plan(paper, "ps")
    assert free.details["initial_heading"] != pytest.approx(0.0, abs=1e-2)


def test_bad_options_are_clear_errors():
    from nogo.errors import NogoError
    with pytest.raises(NogoError, match="speed"):
        PSPlanner(speed="warp")
    with pytest.raises(NogoError, match=r"n_nodes must be a whole number in \[3, 100\], got 2"):
        PSPlanner(n_nodes=2)
    for name, value in (("n_nodes", 10**6), ("n_intervals", 10**6), ("dense", 10**9), ("max_iter", 10**12),
                        ("max_refinements", 10**6)):  # no option asks for unbounded memory or time
        with pytest.raises(NogoError, match=f"{name} must be a whole number in"):
            PSPlanner(**{name: value})
    with pytest.raises(NogoError, match="max_seconds must be a finite number in"):
        PSPlanner(max_seconds=1e300)
    with pytest.raises(NogoError, match="init"):
        PSPlanner(init="magic").plan(Scenario())
    with pytest.raises(NogoError, match="max_seconds"):
        PSPlanner(max_seconds=0)
    with pytest.raises(NogoError, match="max_iter"):
        PSPlanner(max_iter=-1)
    with pytest.raises(NogoError, match="mesh must be one of 'route', 'guess', got 'tangent'"):
        PSPlanner(mesh="tangent")
    with pytest.raises(NogoError, match=r"clearance must be a finite number in \(0, 0.01\], got 2"):
        PSPlanner(clearance=2.0)  # nodes 9 radii out: every path "infeasible"


def test_start_at_the_goal_is_a_trivial_success(paper):
    s = paper.with_start(*paper.goal)
    p = plan(s, "ps")
    assert p.success and p.travel_time == 0.0 and p.details["trivial"]  # nogo.plan's, for every method
    direct = PSPlanner().plan(s)  # the planner itself, asked directly
    assert direct.success and direct.travel_time == 0.0 and direct.details["status"] == "trivial"
    assert plan(s, "exact").length == 0.0


# ---- the turn-limited vehicle ------------------------------------------------------------------------------


@pytest.mark.parametrize("to", ["goal", "neighbourhood"])
def test_turn_limited_ps_agrees_with_the_turn_limited_exact_path(paper, to):
    e = plan(paper, "exact", vehicle="turn-limited", to=to)
    p = plan(paper, "ps", vehicle="turn-limited", to=to)
    assert p.success and e.success
    assert 0 <= p.length / e.length - 1 < 5e-4  # the target 0.05 %; measured 3e-5
    assert p.details["curvature_ratio"] <= 1 + 1e-3
    heading = math.atan2(-800, -600)
    assert p.details["initial_heading"] == pytest.approx(heading, abs=1e-9)
    if to == "neighbourhood":
        assert math.dist(p.points[-1], paper.goal) <= paper.goal_radius
    else:
        assert np.allclose(p.points[-1], paper.goal)


def test_turn_limited_ps_never_beats_the_exact_path_on_random_poses():
    """PS is an independent numerical answer: it may be longer than the exact path by its discretisation,
    never shorter (beyond its tolerance), and where exact finds no clear path PS finds none either."""
    s = dataclasses.replace(builtin_scenario("three_zones"), turn_radius=80.0)
    for _, _, sc in random_free_poses(s, seed=4, n=6, half_width=550):
        e = plan(sc, "exact", vehicle="turn-limited")
        p = plan(sc, "ps", vehicle="turn-limited")
        if e.reason == "unreachable":
            assert not p.success
        elif e.success and p.success:
            assert p.length >= e.length * (1 - 1e-6)
            assert p.length <= e.length * (1 + 5e-4)


def test_turn_limited_ps_needs_a_fixed_speed_and_a_wide_enough_zone():
    with pytest.raises(NogoError, match="speed='fixed'"):
        plan(Scenario(), "ps", vehicle="turn-limited", speed="max")
    with pytest.raises(ScenarioError, match="turn_radius"):
        plan(Scenario(zones=(Zone((0.0, 0.0), 90.0),)), "ps", vehicle="turn-limited")


@pytest.mark.parametrize("vehicle", ["free", "turn-limited"])
@pytest.mark.parametrize("name", ["paper", "three_zones"])
def test_the_exact_guess_satisfies_the_collocated_dynamics_and_the_zone_rows_at_every_node(name, vehicle):
    """The exact route on its own mesh (interval boundaries at its tangent points, where the curvature jumps)
    is a solution of the collocated dynamics D P = h/2 V, D V = h/2 U at every node of every interval,
    the boundary nodes included: each interval's controls there are its own leg's curvature. (They were its
    neighbour's, so the guess began 0.67 off on the paper case and the turn-limited solve took 39 iterations
    instead of 24.) Checked with the LGL differentiation matrix, independently of the transcription. And its
    nodes keep the nodes' radius r (1 + node_margin) from every zone (the route goes round the zones grown so;
    round the zones themselves its arcs ran inside it)."""
    base = dataclasses.replace(builtin_scenario(name), turn_radius=80.0 if name == "three_zones" else None)
    n_nodes, checked = 8, 0
    for _, _, s in random_free_poses(base, 3, 12, 450.0):
        if vehicle == "free":
            s = dataclasses.replace(s, start_heading=None)
        margin = PSConfig().node_margin
        (route,) = initial_guesses(s, "exact", PathOptions(vehicle=vehicle), margin=margin).polylines or (None,)
        if route is None:
            continue
        fractions = initial_mesh(route, max(4, len(mesh_legs(route))))  # as PSPlanner.intervals
        x, u, tf = guess_on_mesh(route, fractions, n_nodes, s.speed)
        for z in s.zones:
            assert np.linalg.norm(x[:, 0:2] - z.center, axis=1).min() >= z.radius * (1 + margin) * (1 - 1e-12)
        D = lgl_diff_matrix(n_nodes)
        for i in range(len(fractions) - 1):
            xi = x[interval_rows(i, n_nodes)]
            half_h = tf * (fractions[i + 1] - fractions[i]) / 2
            scale = half_h * s.speed**2 / min(z.radius for z in s.zones)  # h/2 |U| on the tightest arc
            # straight legs exactly, arcs spectrally (8 nodes: up to 1e-4 of the interval on a long arc)
            assert np.abs(D @ xi[:, 0:2] - half_h * xi[:, 2:4]).max() <= 1e-3 * half_h * s.speed
            assert np.abs(D @ xi[:, 2:4] - half_h * u[i]).max() <= 1e-3 * scale
        checked += 1
    assert checked >= 8


@pytest.mark.parametrize("vehicle", ["free", "turn-limited"])
def test_a_refined_mesh_starts_from_the_solution_itself(paper, vehicle):
    """Splitting intervals keeps the solution: each new interval's states and controls are the old interval's
    polynomials there, so the refined guess meets the new mesh's collocated dynamics as closely as the
    solution met the old one's (finite differences of the velocities across the nodes, used before, were
    off by 1e-2 and more at the tangent points)."""
    planner = PSPlanner(vehicle=vehicle)
    s = planner.resolved(paper)
    (route,) = initial_guesses(s, "exact", planner.config, margin=planner.config.node_margin).polylines
    fractions, x, u, tf = planner.first_mesh(s, route, planner.intervals(route))
    sol = solve(s, planner.config, fractions, x, u, tf, "fixed", True)
    assert sol.converged
    n, D = planner.config.n_nodes, lgl_diff_matrix(planner.config.n_nodes)

    def worst_residual(fr, xs, us, t):
        out = 0.0
        for i in range(len(fr) - 1):
            xi, half_h = xs[interval_rows(i, n)], t * (fr[i + 1] - fr[i]) / 2
            out = max(out, np.abs(D @ xi[:, 0:2] - half_h * xi[:, 2:4]).max() / (half_h * s.speed),
                      np.abs(D @ xi[:, 2:4] - half_h * us[i]).max() / (half_h * s.speed**2 / 240.0))
        return out

    before = worst_residual(sol.fractions, sol.x, sol.u, sol.tf)
    fr, xs, us, t = refine(sol, list(range(len(sol.fractions) - 1)), n)  # every interval split
    assert len(fr) == 2 * len(sol.fractions) - 1 and t == sol.tf
    assert worst_residual(fr, xs, us, t) <= max(10 * before, 1e-9)


@pytest.mark.parametrize("vehicle", ["free", "turn-limited"])
def test_the_node_route_from_a_start_within_the_margin_goes_round_the_zones_themselves(paper, vehicle):
    """A start closer to the zone's edge than the nodes' margin lies inside the grown zone, where no route
    starts: the route round the zone itself is the guess (the same as the exact planner's), not an error."""
    margin = PSConfig().node_margin
    edge = 240.0 * (1 + margin / 2)
    s = dataclasses.replace(paper.with_start(edge * math.cos(0.3), edge * math.sin(0.3)),
                            start_heading=math.pi / 2 + 0.3)  # along the edge, anticlockwise
    route = node_route(s, PathOptions(vehicle=vehicle), margin)
    assert route is not None
    assert route.length == pytest.approx(plan(s, "exact", vehicle=vehicle).length, rel=1e-12)
    grown = node_route(s.with_start(400.0, 400.0), PathOptions(vehicle=vehicle), margin)
    assert grown.length > plan(s.with_start(400.0, 400.0), "exact", vehicle=vehicle).length  # grown there
    outside = with_start_unchecked(s, (-700.0, -700.0), None)  # a map's start beyond the bounds: planned, judged
    assert node_route(outside, PathOptions(vehicle=vehicle), margin).length > 0


def test_an_exact_guess_with_more_legs_than_intervals_gets_one_interval_each():
    """From (340, 260) in three_zones the exact path has 5 legs; on a uniform 4-interval mesh the solution
    cut a zone between nodes even after 3 refinements (entered_zone). With an interval per leg it is clear."""
    s = builtin_scenario("three_zones").with_start(340.0, 260.0)
    p = plan(s, "ps")
    assert p.success and p.details["mesh"]["n_intervals"] >= 5 and p.details["refinements"] == 0
    assert 0 <= gap(p, s) < 1e-4


def test_a_plan_as_the_guess_is_solved_again_on_a_finer_mesh_when_its_curve_cuts_a_zone(paper):
    """A Plan guess (an agent's rollout; here the exact path's polyline) on a coarse mesh with no refinement,
    from a start whose exact path follows the zone's edge a long way (the first mesh, one interval a leg,
    leaves the arc a single cubic): the first curve cuts the zone, so PS solves once more on twice the
    intervals, and succeeds. The straight guess (not a Plan) is not retried, and fails."""
    s = paper.with_start(0.0, 300.0)
    p = plan(s, "ps", init=plan(s, "exact"), n_nodes=4, max_refinements=0)
    assert p.success and p.details["retried_with_intervals"] == 8 and p.details["mesh"]["n_intervals"] == 8
    assert 0 <= gap(p, s) < 1e-3
    q = plan(s, "ps", init="straight", n_nodes=4, max_refinements=0)
    assert not q.success and q.reason == "entered_zone" and "retried_with_intervals" not in q.details


def test_an_unfinished_plan_as_the_guess_is_cut_at_its_first_event_and_completed_to_the_goal(paper):
    """A rollout that enters the zone (here the straight line to the goal) is cut where it enters and
    completed like the straight guess (a detour each side, the better kept); one that reached the
    neighbourhood is the guess as it is. Both reach the optimum."""
    line = path_plan("line", np.array([paper.start, paper.goal]), np.array([0.0, 5.0]))
    p = plan(paper, "ps", init=line)
    assert p.success and p.details["n_guesses"] == 2 and "entered_zone point" in p.details["init"]
    assert 0 <= gap(p, paper) < 1e-4
    ex = plan(paper, "exact", to="neighbourhood")
    for to in ("goal", "neighbourhood"):
        q = plan(paper, "ps", init=ex, to=to)
        assert q.success and q.details["init"].startswith("plan (exact)") and q.details["n_guesses"] == 1
    assert 0 <= gap(plan(paper, "ps", init=ex), paper) < 1e-4
    # from inside the neighbourhood a rollout's first step overshoots the goal: the guess is the line to it
    inside = paper.with_start(-180.0, -420.0)
    step = path_plan("step", np.array([inside.start, [-180.0 - 50 * 0.6, -420.0 + 50 * 0.8]]), np.array([0.0, 0.25]))
    for vehicle in ("free", "turn-limited"):
        t = plan(inside, "ps", init=step, vehicle=vehicle)
        assert t.success and t.details["init"] == "plan (step) from inside the neighbourhood"
        assert -BELOW_OPTIMUM <= t.length / plan(inside, "exact", vehicle=vehicle).length - 1 < 1e-4


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", ["free", "turn-limited"])
def test_a_clear_plan_as_the_guess_is_shortened_on_its_own_side_of_the_zone(paper, vehicle):
    """A clear Plan that wanders (the exact path's polyline with every other point pushed out from the zone)
    is shortened before it is resampled: the note says so, the guess keeps fewer points, and PS reaches the
    optimum of its vehicle from it as from the Plan as it is (``guess_as_is``)."""
    from nogo.planners.ps.guess import initial_guesses
    s = paper.with_start(150.0, 420.0)
    ex = plan(s, "exact", vehicle=vehicle).points
    bumps = ex.copy()
    bumps[1:-1:2] *= 1.0 + 0.08 * np.hypot(*bumps[1:-1:2].T)[:, None] / np.hypot(*bumps[1:-1:2].T).max()
    wander = path_plan("wander", bumps, np.linspace(0.0, 6.0, len(bumps)))
    assert judge_path(s, bumps, stop_at_goal=False).success
    guesses = initial_guesses(s, wander)
    (short,), how = guesses.polylines, guesses.note
    assert guesses.good and guesses.corners == 0  # a few corners between long segments: not rounded
    as_is = initial_guesses(s, wander, shorten=False)
    assert as_is.good and as_is.corners == pytest.approx(s.max_turn)  # a step vehicle's corners: rounded
    assert how == f"plan (wander), shortened from {len(bumps)} to {len(short)} points" and len(short) < len(bumps)
    best = plan(s, "exact", vehicle=vehicle)
    for as_is in (False, True):
        p = plan(s, "ps", init=wander, vehicle=vehicle, guess_as_is=as_is)
        assert p.success and -BELOW_OPTIMUM <= p.length / best.length - 1 < 1e-4
        assert ("shortened" in p.details["init"]) == (not as_is)
    with pytest.raises(NogoError, match="guess_as_is must be True or False"):
        plan(s, "ps", init=wander, guess_as_is="yes")
    with pytest.raises(NogoError, match="guess_as_is applies to a Plan"):
        plan(s, "ps", guess_as_is=True)  # the exact route is not shortened: nothing to leave as it is


def test_a_rollout_is_traversed_along_the_smooth_curve_through_its_points():
    """Closed forms for :func:`smooth_states`: through points on a circle (15 degrees apart) the curve stays
    within 1e-4 of the circle with curvature within 2 % of its own, its tangents at the points bisect the
    chords; through points on a line it is the line, at zero curvature; it passes through every point; and
    corners sharper than its limit stay corners."""
    from nogo.planners.ps.guess import smooth_states
    r = 96.6
    a = np.linspace(0.0, np.pi, 13)
    points = r * np.column_stack([np.cos(a), np.sin(a)])
    chord = 2 * r * math.sin(np.pi / 24)
    s = np.linspace(0.0, 12 * chord, 241)
    pos, tan, curv = smooth_states(points, s)
    assert np.abs(np.linalg.norm(pos, axis=1) / r - 1).max() < 1e-4
    assert np.abs(np.linalg.norm(curv, axis=1) * r - 1).max() < 0.02
    np.testing.assert_allclose(pos[::20], points, atol=1e-9)
    np.testing.assert_allclose(tan[::20], np.column_stack([-np.sin(a), np.cos(a)]), atol=1e-12)
    line = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 6.0], [3.5, 7.0]])
    pos, tan, curv = smooth_states(line, np.linspace(0.0, math.hypot(3.5, 7.0), 9))
    np.testing.assert_allclose(pos, np.linspace(line[0], line[-1], 9), atol=1e-12)
    np.testing.assert_allclose(tan, np.tile([1.0, 2.0], (9, 1)) / math.sqrt(5), atol=1e-12)
    np.testing.assert_allclose(curv, 0.0, atol=1e-12)
    # corners sharper than the limit are kept: the polyline itself
    stairs = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [20.0, 10.0]])
    pos, tan, curv = smooth_states(stairs, np.array([2.5, 5.0, 12.5, 17.5, 27.5]), max_corner=math.pi / 4)
    np.testing.assert_allclose(pos, [[2.5, 0], [5, 0], [10, 2.5], [10, 7.5], [17.5, 10]], atol=1e-12)
    np.testing.assert_allclose(curv, 0.0, atol=1e-12)


@pytest.mark.parametrize("vehicle", ["free", "turn-limited"])
def test_a_plan_round_the_other_side_of_the_zone_is_replaced_by_the_exact_route(paper, vehicle, monkeypatch):
    """A rollout that passes the zone on the side the optimum does not would lead a local optimiser to the
    best path on that side (longer): PS sees that the guess winds round the zone the other way than the exact
    route of the same vehicle and solves from that route instead: the optimum. A guess on the optimum's side
    is solved as it is (and from the route too should that solve fail or end on the other side)."""
    s = paper.with_start(150.0, 320.0)
    best = plan(s, "exact", vehicle=vehicle)
    normal = np.array([-(s.goal[1] - s.start[1]), s.goal[0] - s.start[0]]) / math.dist(s.start, s.goal)

    def guess(side):
        return path_plan("guess", np.array([s.start, normal * side * 1.5 * 240.0, s.goal]), np.linspace(0, 6, 3))

    how = {}
    for side in (1, -1):
        p = plan(s, "ps", init=guess(side), vehicle=vehicle)
        assert p.success and -BELOW_OPTIMUM <= p.length / best.length - 1 < 1e-4
        how[side] = p.details.get("other_side")
    assert set(how.values()) == {None, "1 of 1 guesses"}
    # without that check the guess on the other side leads to a longer path
    import nogo.planners.ps.planner as ps_planner
    monkeypatch.setattr(ps_planner, "_same_sides", lambda *args: True)
    wrong = next(side for side, h in how.items() if h)
    stuck = plan(s, "ps", init=guess(wrong), vehicle=vehicle)
    assert stuck.success and stuck.length > best.length * 1.005


@pytest.mark.parametrize("status, converged", [("Restoration_Failed", False), ("Solved_To_Acceptable_Level", True)])
def test_a_warm_solve_from_a_plan_that_fails_is_tried_once_more_cold(paper, monkeypatch, status, converged):
    """From a rollout that reached the goal the solver starts with a small barrier parameter; should that solve
    fail, or stop at the acceptable level (short of the optimum), PS solves once more from the same guess with
    the default (cold) start, keeps the better, and reports it (a failure in its phases, a stop at the
    acceptable level as ``retried_cold``)."""
    import nogo.planners.ps.planner as ps_planner
    real, calls = ps_planner.solve, []

    def warm_falls_short(scenario, cfg, fractions, x, u, tf, speed, warm, multipliers=None):
        calls.append(warm)
        sol = real(scenario, cfg, fractions, x, u, tf, speed, warm, multipliers)
        return dataclasses.replace(sol, converged=converged, status=status) if warm else sol

    monkeypatch.setattr(ps_planner, "solve", warm_falls_short)
    guess = plan(paper, "exact", to="neighbourhood")
    p = plan(paper, "ps", init=guess)
    assert calls[0] and not calls[-1] and p.success
    if converged:
        assert p.details["retried_cold"] == status
    else:  # retried where the solve failed, for any guess (below)
        assert [ph["status"] for ph in p.details["phases"]][:2] == [status, "Solve_Succeeded"]
    assert 0 <= gap(p, paper) < 1e-4


@pytest.mark.parametrize("speed, vehicle", [("fixed", "free"), ("max", "free"), ("fixed", "turn-limited")])
def test_a_failed_warm_solve_is_tried_once_more_cold_for_every_guess(paper, monkeypatch, speed, vehicle):
    """From the exact guess too (the max-speed model from it can cycle to the iteration limit: (-280, 400)
    and (460, 0) on the paper grid did), a warm solve that fails is solved once more cold from the same guess,
    and the two solves are the plan's phases."""
    import nogo.planners.ps.planner as ps_planner
    real, calls = ps_planner.solve, []

    def warm_fails(scenario, cfg, fractions, x, u, tf, model, warm, multipliers=None):
        calls.append(warm)
        sol = real(scenario, cfg, fractions, x, u, tf, model, warm, multipliers)
        return dataclasses.replace(sol, converged=False, status="Maximum_Iterations_Exceeded") if warm else sol

    monkeypatch.setattr(ps_planner, "solve", warm_fails)
    p = plan(paper, "ps", speed=speed, vehicle=vehicle)
    assert calls == [True, False] and p.success
    assert [ph["status"] for ph in p.details["phases"]] == ["Maximum_Iterations_Exceeded", "Solve_Succeeded"]
    assert 0 <= p.length / plan(paper, "exact", vehicle=vehicle).length - 1 < 1e-4


@pytest.mark.parametrize("vehicle", ["free", "turn-limited"])
def test_bounds_that_cut_a_zone_agree_with_the_exact_planner(vehicle):
    """A zone over the top bound between start and goal: the PS nodes keep to the bounds, and PS lands on the
    exact planner's path under the zone (the plane's way over it leaves them), for both vehicles (the
    turn-limited exact path there is the shortest found, not proven)."""
    s = Scenario(start=(-400.0, 500.0), goal=(400.0, 500.0), zones=(Zone((0.0, 450.0), 240.0),),
                 start_heading=0.0 if vehicle == "turn-limited" else None)
    exact = plan(s, "exact", vehicle=vehicle)
    ps = plan(s, "ps", vehicle=vehicle)
    assert exact.success and ps.success and judge_path(s, ps.points, stop_at_goal=False).success
    assert abs(ps.length / exact.length - 1) < 5e-4
    assert ps.length > plan(dataclasses.replace(s, bounds=((-1e4, 1e4), (-1e4, 1e4))), "exact", vehicle=vehicle).length


def test_a_start_heading_pinned_away_from_the_path_is_refined_until_clear():
    """The free vehicle headed north-east from (376, 223), its path south-west round the zone: the first
    interval turns sharply, cuts the zone, and is halved until it does not (4-5 refinements; with 3 it
    failed, entered_zone). The answer is judged and no shorter than the free vehicle's exact path, which turns
    at once (the gap is the turn's cost)."""
    s = dataclasses.replace(builtin_scenario("paper"), start=(376.0, 223.0), start_heading=0.79)
    p = plan(s, "ps")
    assert p.success and judge_path(s, p.points, stop_at_goal=False).success
    assert p.details["refinements"] > 3
    assert 1 < p.length / plan(s, "exact").length < 1.05


@pytest.mark.parametrize("name, start, heading, was", [
    ("paper", (-580.0, 577.0), -math.pi, "out_of_bounds"),  # 20 from the corner, headed out of the bounds
    ("goal_behind", (275.0, -133.0), 2.356, "entered_zone"),  # the curve check clear, the polyline not
])
def test_a_polyline_the_judge_fails_is_refined_where_it_fails(name, start, heading, was):
    """The nodes keep to the bounds and the zones, and the curve check samples each interval; the judge,
    which decides the plan, tests the returned polyline's segments. Where it finds a cut (the curve leaving
    the bounds between nodes, or coming closer between the curve check's samples than they show), that
    interval is refined: these failed before (``was``) and are judged clear now."""
    s = dataclasses.replace(builtin_scenario(name), start=start, start_heading=heading)
    p = plan(s, "ps")
    assert p.success and judge_path(s, p.points, stop_at_goal=False).success, was
    assert p.details["refinements"] >= 1


@pytest.mark.parametrize("vehicle, most", [("free", 15), ("turn-limited", 30)])
def test_the_paper_case_converges_from_the_exact_guess_in_few_iterations(paper, vehicle, most):
    """The headline case, guarded: IPOPT's iterations are deterministic on one install, and a guess that
    makes this case detour through a restoration phase (108 iterations) is a regression whatever it does to
    a grid's mean."""
    p = plan(paper, "ps", vehicle=vehicle)
    assert p.success and p.details["refinements"] == 0
    assert p.details["iterations"] <= most, p.details["phases"]


def test_the_paper_case_without_the_oracle_converges_as_from_the_exact_guess(paper):
    """The same guard with nothing from the exact planner: the grid path pulled taut is the exact route here."""
    p = plan(paper, "ps", oracle="none")
    assert p.success and p.details["init"] == "grid (no exact planner)" and p.details["refinements"] == 0
    assert p.details["iterations"] <= 15, p.details["phases"]
    assert p.length == pytest.approx(exact_length(paper), rel=1e-4)


def _forbid_the_exact_planner(monkeypatch):
    """Every entry point of the exact planner (the oracle's routes and lengths, the goal's graph, the
    turn-limited route, the vehicles' routes and references) made to raise, wherever it was imported."""
    import sys

    import nogo.shortest.dubins
    import nogo.shortest.goal_graph
    import nogo.shortest.oracle
    from nogo.vehicles import FreeVehicle, TurnLimitedVehicle, Vehicle

    def forbidden(*args, **kwargs):
        raise AssertionError("the exact planner was asked")

    oracle = {getattr(nogo.shortest.oracle, name) for name in ("shortest_route", "free_route", "exact_length",
                                                               "exact_lengths", "exact_length_to_neighbourhood",
                                                               "exact_lengths_to_neighbourhood")}
    oracle |= {nogo.shortest.goal_graph.goal_graph, nogo.shortest.goal_graph.closed_form,
               nogo.shortest.dubins.turn_limited_route}
    for module in [m for name, m in sys.modules.items() if name.startswith("nogo") and m is not None]:
        for attr, value in list(vars(module).items()):
            if callable(value) and value in oracle:
                monkeypatch.setattr(module, attr, forbidden)
    for cls in (Vehicle, FreeVehicle, TurnLimitedVehicle):
        for method in ("route", "references"):
            if method in vars(cls):
                monkeypatch.setattr(cls, method, forbidden)


@pytest.mark.parametrize("name, vehicle", [("paper", "free"), ("three_zones", "free"), ("goal_behind", "free"),
                                           ("paper", "turn-limited")])
def test_ps_without_the_oracle_asks_the_exact_planner_nothing(monkeypatch, name, vehicle):
    s = builtin_scenario(name)
    starts = [s.start, (450.0, -300.0), (-450.0, 350.0)]
    exact = [plan(s.with_start(*p), "exact", vehicle=vehicle).length for p in starts]
    rollout = plan(s, "pursuit")  # a Plan as the guess, made while the exact planner may be asked
    _forbid_the_exact_planner(monkeypatch)
    with pytest.raises(AssertionError, match="exact planner was asked"):
        plan(s, "ps", vehicle=vehicle)  # the default oracle asks it
    for p, best in zip(starts, exact, strict=True):
        ps = PSPlanner(vehicle=vehicle, oracle="none").plan(s.with_start(*p))
        assert ps.success and ps.details["init"] == "grid (no exact planner)", (p, ps.reason)
        assert -1e-9 <= ps.length / best - 1 < 1e-3, p  # never below the optimum but by rounding
    guided = PSPlanner(vehicle=vehicle, oracle="none", init=rollout).plan(s)
    assert guided.success and "from_route" not in guided.details and "other_side" not in guided.details


def test_a_replan_from_the_shifted_solution_agrees_with_a_fresh_plan_in_fewer_iterations(paper):
    from nogo.planners.ps.verify import shift
    planner = PSPlanner()
    first = planner.plan(paper)
    sol = planner.last_solution
    fractions, x, _, tf = shift(sol, 0.5, planner.config.n_nodes)
    assert fractions[0] == 0 and fractions[-1] == 1 and tf == pytest.approx(sol.tf - 0.5)
    here = np.interp(0.5, first.times, first.points[:, 0]), np.interp(0.5, first.times, first.points[:, 1])
    assert x[0, :2] == pytest.approx(here, abs=1e-3)  # the shifted guess starts where the path was at 0.5 s
    heading = math.atan2(x[0, 3], x[0, 2])
    later = with_start_unchecked(paper, here, heading)
    again = planner.replan(later, 0.5)
    fresh = PSPlanner().plan(later)
    assert again.success and fresh.success
    assert again.travel_time == pytest.approx(fresh.travel_time, rel=1e-6)
    assert again.travel_time == pytest.approx(first.travel_time - 0.5, rel=1e-4)  # the rest of an optimum
    blind = PSPlanner(oracle="none").plan(later)  # what a fresh plan costs with no exact planner to lean on
    assert again.details["iterations"] <= fresh.details["iterations"] <= blind.details["iterations"]
    assert shift(sol, 0.95 * sol.tf, planner.config.n_nodes) is None  # too little left to shift


@pytest.mark.parametrize("name, start", [("patrol", None), ("narrow_gap", (-500.0, 400.0))])  # refined 4 times
def test_a_plan_over_budget_fails_honestly_and_a_replan_goes_on_from_where_it_stopped(name, start):
    s = builtin_scenario(name)
    s = s if start is None else s.with_start(*start)
    full = PSPlanner(oracle="none").plan(s)
    planner = PSPlanner(oracle="none", budget=1e-6)  # spent at once: the first guess's first solve, no more
    cut = planner.plan(s)
    assert not cut.success and cut.reason == "over_budget"
    assert cut.details["iterations"] < full.details["iterations"] and cut.details["refinements"] == 0
    assert planner.last_solution is not None  # the refined mesh it stopped at
    again = None
    for _ in range(6):  # one solve a call, each on the mesh the last one refined
        again = planner.replan(s, 0.0)
        if again is not None:
            break
    assert again is not None and judge_path(s, again.points).success
    assert again.travel_time == pytest.approx(full.travel_time, rel=1e-4)


def test_a_budget_is_a_positive_number_of_seconds():
    for bad in (0, -1.0, float("nan"), "fast"):
        with pytest.raises(NogoError, match="budget must be"):
            PSConfig(budget=bad)
    assert PSConfig(budget=0.05).budget == 0.05


def test_the_grid_path_pulled_taut_is_the_exact_route_where_it_keeps_the_optimums_sides():
    from nogo.geometry import segments_clear, winding_angles
    from nogo.layouts import HELD_OUT, random_layouts
    from nogo.planners.ps.grid_guess import grid_path, taut_route
    from nogo.shortest.routes import sample_route
    from nogo.vehicles.step import sample_starts
    rng = np.random.default_rng(11)
    cases = [(s, p) for s in random_layouts(30, 5, HELD_OUT) for p in [s.start, *sample_starts(s, rng, 4)]]
    cases += [(builtin_scenario("goal_behind"), p) for p in [(500.0, -400.0), (200.0, -300.0), (-100.0, -100.0)]]
    equal = tried = 0
    for s, p in cases:
        s = s.with_start(*p)
        best, path = plan(s, "exact"), grid_path(s)
        if path is None or len(path) < 3 or not best.success:
            continue
        route = taut_route(s, path)
        tried += 1
        if route is None:
            continue
        c, r = np.array([z.center for z in s.zones]), np.array([z.radius for z in s.zones])
        pts, _ = sample_route(route, s.speed, 0.01)
        assert segments_clear(pts[:-1], pts[1:], c, r * (1 - 1e-9)).all()  # clear, and ...
        assert route.length < np.hypot(*np.diff(path, axis=0).T).sum()  # ... shorter than the grid's path
        assert route.length >= best.length * (1 - 1e-12)  # never below the global optimum
        # on the optimum's side of every zone: the optimum itself (the exact planner, independent geometry)
        if (np.abs(winding_angles(pts, c) - winding_angles(best.points, c)) < math.pi).all():
            assert route.length == pytest.approx(best.length, rel=1e-9), p
            equal += 1
    assert tried >= 20 and equal >= 0.8 * tried, (equal, tried)
