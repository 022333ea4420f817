import math

import numpy as np
import pytest

from nogo.geometry import (
    first_bounds_exit,
    first_disc_entry,
    max_penetration,
    polyline_length,
    segment_point_distance,
    shortcut_polyline,
    winding_angles,
    wrap_angle,
)


def entry(p0, p1, c=(0.0, 0.0), r=1.0, inclusive=False):
    return first_disc_entry([p0], [p1], [c], [r], inclusive=inclusive)[0, 0]


def test_segment_through_disc_enters_where_it_crosses_the_circle():
    assert entry((-2.0, 0.0), (2.0, 0.0)) == pytest.approx(0.25)


def test_segment_that_stops_short_or_misses_does_not_enter():
    assert entry((-3.0, 0.0), (-1.5, 0.0)) == math.inf
    assert entry((-2.0, 1.5), (2.0, 1.5)) == math.inf
    assert entry((1.5, 0.0), (3.0, 0.0)) == math.inf  # moving away


def test_tangent_segment_enters_the_open_disc_but_touches_the_closed_one():
    assert entry((-2.0, 1.0), (2.0, 1.0)) == math.inf
    assert entry((-2.0, 1.0), (2.0, 1.0), inclusive=True) == pytest.approx(0.5)


def test_segment_ending_on_the_circle_enters_only_the_closed_disc():
    assert entry((-2.0, 0.0), (-1.0, 0.0)) == math.inf
    assert entry((-2.0, 0.0), (-1.0, 0.0), inclusive=True) == pytest.approx(1.0)


def test_segment_starting_inside_enters_at_zero():
    assert entry((0.0, 0.0), (5.0, 0.0)) == 0.0


def test_degenerate_segment():
    assert entry((3.0, 0.0), (3.0, 0.0)) == math.inf
    assert entry((0.5, 0.0), (0.5, 0.0)) == 0.0


def test_batch_shape_matches_pairwise_calls():
    rng = np.random.default_rng(0)
    p0, p1 = rng.uniform(-3, 3, (20, 2)), rng.uniform(-3, 3, (20, 2))
    c, r = rng.uniform(-2, 2, (4, 2)), rng.uniform(0.2, 1.5, 4)
    t = first_disc_entry(p0, p1, c, r)
    assert t.shape == (20, 4)
    for i in range(20):
        for j in range(4):
            assert t[i, j] == entry(p0[i], p1[i], c[j], r[j])


def test_closed_and_open_discs_in_one_call_match_separate_calls():
    # the judge tests the zones (open) and the goal (closed) in one call; touching is where they differ
    rng = np.random.default_rng(2)
    p0 = np.vstack([[-2.0, 1.0], [-2.0, 0.0], rng.uniform(-3, 3, (30, 2))])
    p1 = np.vstack([[2.0, 1.0], [-1.0, 0.0], rng.uniform(-3, 3, (30, 2))])
    c, r = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, -1.0]]), np.array([1.0, 1.0, 0.7])
    closed = np.array([False, True, True])
    t = first_disc_entry(p0, p1, c, r, inclusive=closed)
    for j in range(3):
        assert np.array_equal(t[:, j], first_disc_entry(p0, p1, c[j:j + 1], r[j:j + 1], bool(closed[j]))[:, 0])
    assert t[0, 0] == math.inf and t[0, 1] == pytest.approx(0.5)  # the tangent touches only the closed disc
    assert t[1, 0] == math.inf and t[1, 1] == 1.0


def test_entry_agrees_with_dense_sampling():
    rng = np.random.default_rng(1)
    s = np.linspace(0, 1, 20001)
    for _ in range(200):
        p0, p1 = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        pts = p0 + s[:, None] * (p1 - p0)
        inside = np.linalg.norm(pts, axis=1) < 1.0
        t = entry(p0, p1)
        if inside.any():
            assert t == pytest.approx(s[np.argmax(inside)], abs=1e-4)
        else:
            assert t == math.inf or t > 1 - 1e-4


def test_bounds_exit():
    b = ((-1.0, 1.0), (-1.0, 1.0))
    t = first_bounds_exit([[0.0, 0.0], [0.0, 0.0], [0.5, 0.5], [2.0, 0.0]],
                          [[2.0, 0.0], [0.5, 0.5], [0.5, 3.0], [0.0, 0.0]], b)
    assert t[0] == pytest.approx(0.5) and t[1] == math.inf and t[2] == pytest.approx(0.2) and t[3] == 0.0


def test_bounds_exit_agrees_with_dense_sampling_and_keeps_the_edge_inside():
    b = ((-1.0, 2.0), (-0.5, 1.0))
    rng = np.random.default_rng(3)
    p0, p1 = rng.uniform(-2, 3, (300, 2)), rng.uniform(-2, 3, (300, 2))
    t = first_bounds_exit(p0, p1, b)
    s = np.linspace(0, 1, 20001)
    for i in range(len(p0)):
        pts = p0[i] + s[:, None] * (p1[i] - p0[i])
        out = (pts[:, 0] < -1) | (pts[:, 0] > 2) | (pts[:, 1] < -0.5) | (pts[:, 1] > 1)
        if out.any():
            assert t[i] == pytest.approx(s[np.argmax(out)], abs=1e-4)
        else:
            assert t[i] == math.inf
    # ending on the edge, or at a corner, stays inside the closed box; through the corner leaves at it
    t = first_bounds_exit([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]], [[2.0, 1.0], [2.0, 0.0], [4.0, 2.0]], b)
    assert t[0] == math.inf and t[1] == math.inf and t[2] == pytest.approx(0.5)


def test_distances_and_lengths():
    assert segment_point_distance([[0.0, 0.0]], [[2.0, 0.0]], [[1.0, 1.0], [3.0, 0.0]])[0] == pytest.approx([1, 1])
    assert polyline_length([[0, 0], [3, 4], [3, 0]]) == 9.0
    assert polyline_length([[1.0, 2.0]]) == 0.0 and polyline_length(np.zeros((0, 2))) == 0.0


def test_polyline_length_is_the_sum_of_euclidean_norms_bit_for_bit():
    """The same number as np.linalg.norm of the differences, summed (every length printed is this sum)."""
    rng = np.random.default_rng(7)
    for n in (2, 3, 22, 200):
        pts = rng.normal(size=(n, 2)) * rng.uniform(0.01, 1e4)
        assert polyline_length(pts) == float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    assert max_penetration([[-2.0, 0.5], [2.0, 0.5]], [[0.0, 0.0]], [1.0]) == pytest.approx(0.5)
    assert wrap_angle(3 * math.pi) == pytest.approx(-math.pi)


def test_winding_angles_count_the_turns_round_each_centre():
    """Closed forms: a square round the origin counter-clockwise turns 2 pi round it and 0 round a point
    outside; the two halves of a circle from (-2, 0) to (2, 0), over and under the origin, turn -pi and +pi;
    a dense circle sampled twice round, 4 pi."""
    square = np.array([[1, -1], [1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    np.testing.assert_allclose(winding_angles(square, np.array([[0.0, 0.0], [5.0, 0.0]])), [2 * np.pi, 0.0],
                               atol=1e-12)
    over = np.array([[-2.0, 0.0], [0.0, 1.0], [2.0, 0.0]])
    under = over * [1, -1]
    c = np.zeros((1, 2))
    np.testing.assert_allclose([winding_angles(over, c)[0], winding_angles(under, c)[0]], [-np.pi, np.pi])
    a = np.linspace(0, 4 * np.pi, 97)
    np.testing.assert_allclose(winding_angles(np.column_stack([np.cos(a), np.sin(a)]) * 3 + 1, [[1.0, 1.0]]),
                               [4 * np.pi])


def _over_the_disc(rng, side=1.0, n_arc=400):
    """A clear polyline from (-3, 0) to (3, 0) round the unit disc on one side: the tangent legs zigzagged
    away from the disc, the arc as a polygon whose sides just clear it."""
    t = math.acos(1 / 3)  # the tangent points' angle from the x axis
    a = np.linspace(np.pi - t, t, n_arc)
    rho = (1 + 1e-6) / math.cos((a[0] - a[1]) / 2)
    arc = rho * np.column_stack([np.cos(a), np.sin(a)])
    legs = []
    for p, q in (([-3.0, 0.0], arc[0]), (arc[-1], [3.0, 0.0])):
        f = np.linspace(0, 1, 30)[1:-1, None]
        line = np.asarray(p) + f * (np.asarray(q) - np.asarray(p))
        normal = np.array([-(q[1] - p[1]), q[0] - p[0]]) / math.dist(p, q)
        normal *= np.sign(normal @ (np.asarray(p) + np.asarray(q)))  # away from the disc
        legs.append(line + np.abs(rng.normal(0, 0.1, (len(f), 1))) * normal)
    pts = np.vstack([[-3.0, 0.0], legs[0], arc, legs[1], [3.0, 0.0]])
    return pts * [1.0, side]


def test_shortcut_polyline_pulls_a_clear_path_taut_to_the_exact_shortest_length():
    """Closed form: round the unit disc from (-3, 0) to (3, 0) the shortest path is 2 sqrt(8) + pi - 2 acos(1/3)
    long. A zigzagged path over the disc shortens to within 1e-4 of it (never below), and one under it to the
    same length under it (the same side kept: its winding angle round the centre unchanged)."""
    rng = np.random.default_rng(3)
    exact = 2 * math.sqrt(8) + math.pi - 2 * math.acos(1 / 3)
    c, r = np.zeros((1, 2)), np.ones(1)
    for side in (1.0, -1.0):
        pts = _over_the_disc(rng, side)
        assert polyline_length(pts) > exact + 0.3 and max_penetration(pts, c, r) <= 0
        short = shortcut_polyline(pts, c, r)
        assert exact <= polyline_length(short) < exact + 1e-4
        np.testing.assert_allclose(winding_angles(short, c), winding_angles(pts, c), atol=1e-9)
        assert np.sign(short[1:-1, 1]).tolist() == [side] * (len(short) - 2)


def test_shortcut_polyline_keeps_the_class_of_a_path_that_loops_round_a_disc():
    """A path that circles the disc once before going on over it keeps its loop (its winding angle 2 pi more
    than the taut path's): a straight shortcut from the start would pass the disc on the same side but in
    another class. A path with nothing in the way becomes the segment between its ends."""
    rng = np.random.default_rng(4)
    c, r = np.zeros((1, 2)), np.ones(1)
    a = np.linspace(-np.pi, np.pi, 200)
    loop = 2.0 * np.column_stack([np.cos(a), -np.sin(a)]) + [-1.0, 0.0]  # (-3, 0) round the disc, clockwise
    over = _over_the_disc(rng)
    pts = np.vstack([loop[:-1], over])
    short = shortcut_polyline(pts, c, r)
    np.testing.assert_allclose(winding_angles(short, c), winding_angles(pts, c), atol=1e-9)
    assert abs(winding_angles(short, c)[0] - winding_angles(shortcut_polyline(over, c, r), c)[0]) > 6
    free = np.column_stack([np.linspace(5, 9, 20), rng.normal(0, 0.3, 20)])
    np.testing.assert_array_equal(shortcut_polyline(free, c, r), free[[0, -1]])


def test_shortcut_polyline_on_random_clear_paths_among_several_discs():
    """Random walks clear of three discs: the shortened path keeps both ends and a subset of the vertices in
    order, stays clear, is no longer, and winds round every centre as the walk does."""
    rng = np.random.default_rng(5)
    c = np.array([[0.0, 0.0], [3.0, 1.0], [-2.0, 2.5]])
    r = np.array([1.0, 0.8, 0.6])
    done = 0
    while done < 30:
        steps = [np.array([-4.0, -3.0])]
        while len(steps) < 60:
            q = steps[-1] + rng.normal(0, 0.4, 2)
            if max_penetration(np.array([steps[-1], q]), c, r) < 0:
                steps.append(q)
        pts = np.array(steps)
        short = shortcut_polyline(pts, c, r)
        rows = [int(np.flatnonzero((pts == v).all(axis=1))[0]) for v in short]
        assert rows[0] == 0 and rows[-1] == len(pts) - 1 and rows == sorted(rows)
        assert max_penetration(short, c, r) <= 0 and polyline_length(short) <= polyline_length(pts) + 1e-12
        np.testing.assert_allclose(winding_angles(short, c), winding_angles(pts, c), atol=1e-9)
        done += len(short) < len(pts)


def test_the_pruned_segment_and_point_tests_agree_with_every_pair():
    """segments_clear and points_free ask only the pairs whose boxes meet, a chunk at a time: the same answers
    as the test of every pair, on random segments and discs (chunks smaller than the inputs)."""
    import nogo.geometry as g
    from nogo.geometry import first_disc_entry, points_free, segments_clear
    rng = np.random.default_rng(3)
    centers, radii = rng.uniform(-500, 500, (60, 2)), rng.uniform(1, 120, 60)
    p0, p1 = rng.uniform(-600, 600, (3000, 2)), rng.uniform(-600, 600, (3000, 2))
    p1[:500] = p0[:500] + rng.uniform(-5, 5, (500, 2))  # short ones too
    every = ~np.isfinite(first_disc_entry(p0, p1, centers, radii)).any(axis=1)
    old, g.CLEAR_CHUNK = g.CLEAR_CHUNK, 257
    try:
        assert np.array_equal(segments_clear(p0, p1, centers, radii), every)
        angle = rng.uniform(0, 2 * np.pi, 3000)
        edge = centers[np.arange(3000) % 60] + (radii[np.arange(3000) % 60] * (1 + rng.choice([-1e-13, 0, 1e-13],
                                                3000)))[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
        for pts in (p0, edge):  # anywhere, and on the circles within a rounding of them (the grid's cells)
            direct = ~(np.hypot(*(pts[:, None] - centers[None]).transpose(2, 0, 1)) < radii).any(axis=1)
            assert np.array_equal(points_free(pts, centers, radii), direct)
    finally:
        g.CLEAR_CHUNK = old
    assert 0 < every.sum() < len(every)
    loops = g.segments_clear_each(p0[:400], p1[:400], centers, radii)  # the loop form numba compiles, plain
    assert np.array_equal(loops, every[:400])
    kernels = pytest.importorskip("nogo.kernels")
    assert np.array_equal(kernels.segments_clear_each(p0, p1, centers, radii), every)


def test_winding_tells_the_two_sides_of_a_zone_apart_for_paths_with_different_ends():
    """The comparison the report makes between an agent's rollout (closed to the goal) and the exact path:
    the same side differs by less than pi, the other side by about 2 pi."""
    from nogo.geometry import winding_angles
    c = np.array([[0.0, 0.0]])
    above = np.array([[-300.0, 0.0], [0.0, 260.0], [300.0, 0.0]])
    below = np.array([[-300.0, 0.0], [0.0, -260.0], [300.0, 0.0]])
    rollout = np.vstack([[-300.0, 0.0], [-100.0, 280.0], [260.0, 40.0], [300.0, 0.0]])  # ends near, then closed
    assert abs(winding_angles(rollout, c) - winding_angles(above, c))[0] < np.pi
    assert abs(winding_angles(rollout, c) - winding_angles(below, c))[0] >= np.pi
