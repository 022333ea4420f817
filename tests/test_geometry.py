import math

import numpy as np
import pytest

from nogo.geometry import (first_bounds_exit, first_disc_entry, max_penetration, polyline_length,
                           segment_point_distance, winding_angles, wrap_angle)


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
