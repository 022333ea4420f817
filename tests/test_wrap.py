"""The wrap bound (nogo.vehicles.step_optimum.wrap_bound): its geometry against the exact planner and finite
differences, its interval enclosures against sampling, and the proof against paths that exist."""

import math

import numpy as np
import pytest

from nogo.geometry import segment_point_distance
from nogo.planners import plan
from nogo.scenario import Scenario, Zone
from nogo.shortest.oracle import exact_lengths
from nogo.vehicles.step import initial_heading
from nogo.vehicles.step_optimum.intervals import _angles, _gradient, _icos, _IVec, _point, geo
from nogo.vehicles.step_optimum.window import EXTENT, _clearances, _value, _vertices, _window
from nogo.vehicles.step_optimum.wrap_bound import _bounds, _chain, _clearance_columns, _search, wrap_refutes

R = 240.0


def _outside(rng, n, low=R + 1.0, high=560.0):
    r, a = rng.uniform(low, high, n), rng.uniform(-math.pi, math.pi, n)
    return np.column_stack([r * np.cos(a), r * np.sin(a)])


def test_geo_is_the_exact_planners_length_round_one_zone():
    # the closed form both use (round_length), and the exact planner's route built from its tangent points and
    # drawn as a judged polyline round the zone (circumscribed, so a little longer: 1e-4 rad between samples)
    rng = np.random.default_rng(3)
    p, q = _outside(rng, 60), _outside(rng, 60)
    ours = geo(p, q, R)
    for i in range(len(p)):
        s = Scenario(start=tuple(p[i]), goal=tuple(q[i]), zones=(Zone((0.0, 0.0), R),))
        assert ours[i] == pytest.approx(exact_lengths(s, p[i:i + 1])[0], rel=1e-9, abs=1e-7)
        drawn = plan(s, "exact", arc_step=1e-3)
        assert drawn.success and ours[i] <= drawn.length + 1e-7 and drawn.length == pytest.approx(ours[i], rel=1e-6)


def test_geo_is_continuous_into_the_zone():
    # the extension inside the zone (a point counts as its projection on the edge) meets geo at the edge,
    # on the side facing the other point (where the segment is clear) as behind it; with one point inside too
    rng = np.random.default_rng(9)
    p = _outside(rng, 400, R + 0.5, 600.0)
    a = rng.uniform(-math.pi, math.pi, 400)
    edge = R * np.column_stack([np.cos(a), np.sin(a)])
    for eps in (1e-6, 1e-3):
        out, inn = geo(p, edge * (1 + eps / R), R), geo(p, edge * (1 - eps / R), R)
        assert np.abs(out - inn).max() < 3 * eps
        assert np.abs(geo(edge * (1 - eps / R), p, R) - inn).max() < 1e-9  # symmetric
    visible = np.linalg.norm(p - edge, axis=1) < np.sqrt((p * p).sum(1) - R * R)
    assert 50 < visible.sum() < 350  # both sides sampled


def test_box_angles_hold_every_direction_and_are_attained():
    # the angles of boxes seen from a point, from the two corners picked by where the box lies, against
    # points all round each box's edge; the ends are corners' directions; unknown only where the box holds
    # the point or spans pi or more
    rng = np.random.default_rng(2)
    view = (3.0, -7.0)
    c = rng.uniform(-100, 100, (20000, 2))
    half = np.exp(rng.uniform(-5, 4, (20000, 2)))
    b = _IVec(c[:, 0] - half[:, 0], c[:, 0] + half[:, 0], c[:, 1] - half[:, 1], c[:, 1] + half[:, 1])
    lo, hi, unknown = _angles(view, b)
    t = np.linspace(0, 1, 41)[:, None]
    edge = [(b.xlo + t * (b.xhi - b.xlo), b.ylo + 0 * t), (b.xlo + t * (b.xhi - b.xlo), b.yhi + 0 * t),
            (b.xlo + 0 * t, b.ylo + t * (b.yhi - b.ylo)), (b.xhi + 0 * t, b.ylo + t * (b.yhi - b.ylo))]
    for x, y in edge:
        ahead = (np.arctan2(y - view[1], x - view[0]) - lo) % (2 * math.pi)
        assert (unknown | (ahead <= hi - lo + 1e-12) | (ahead >= 2 * math.pi - 1e-12)).all()
    corners = [np.arctan2(y - view[1], x - view[0]) for x in (b.xlo, b.xhi) for y in (b.ylo, b.yhi)]
    for end in (lo, hi):
        gap = np.min([np.abs((end - a + math.pi) % (2 * math.pi) - math.pi) for a in corners], axis=0)
        assert (unknown | (gap < 1e-12)).all()
    holds = (b.xlo <= view[0]) & (view[0] <= b.xhi) & (b.ylo <= view[1]) & (view[1] <= b.yhi)
    assert (unknown == (holds | (hi - lo >= math.pi))).all() and 10 < unknown.sum() < 1000


def test_interval_cosine_holds_every_value():
    rng = np.random.default_rng(4)
    lo = rng.uniform(-10, 10, 500)
    hi = lo + rng.uniform(0, 4, 500)
    clo, chi = _icos(lo, hi)
    for a, b, c0, c1 in zip(lo, hi, clo, chi, strict=False):
        v = np.cos(np.linspace(a, b, 400))
        assert c0 <= v.min() + 1e-12 and v.max() - 1e-12 <= c1


def _boxes(rng, view, n):
    """Boxes of many sizes: anywhere, astride the tangent lines from ``view``, astride the ray behind the zone
    (where the shorter way round changes), and reaching into the zone."""
    rv = np.linalg.norm(view)
    tangent_angle = math.asin(R / rv)
    centres = [_outside(rng, n, R - 20.0)]
    to_o = math.atan2(-view[1], -view[0])
    for sign in (1, -1):  # along a tangent line from view, beyond the tangent point and before it
        a = to_o + sign * tangent_angle
        t = rng.uniform(0.2, 1.8, n) * math.sqrt(rv * rv - R * R)
        centres.append(view + t[:, None] * np.array([math.cos(a), math.sin(a)]))
    behind = -view / rv
    centres.append(rng.uniform(R, 550, n)[:, None] * behind + rng.normal(0, 5, (n, 2)))
    c = np.vstack(centres)
    half = np.exp(rng.uniform(math.log(0.05), math.log(40.0), len(c)))[:, None] * rng.uniform(0.3, 1, (len(c), 2))
    return c - half, c + half


def test_the_gradient_enclosure_holds_the_derivative_of_geo():
    rng = np.random.default_rng(5)
    for view in (np.array([420.0, 220.0]), np.array([-200.0, -400.0]), np.array([0.0, 250.0])):
        lo, hi = _boxes(rng, view, 150)
        enc, (spin_lo, spin_hi) = _gradient(_point(view, len(lo)), R, _IVec(lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1]))
        box = np.repeat(np.arange(len(lo)), 12)  # 12 random points in each box, all at once
        pts = lo[box] + rng.uniform(0, 1, (len(box), 2)) * (hi[box] - lo[box])
        keep = (np.linalg.norm(pts, axis=1) > R / 2 + 1) & (np.linalg.norm(pts - view, axis=1) > 1e-3)
        box, pts = box[keep], pts[keep]
        h = 1e-6 * np.maximum(1.0, np.linalg.norm(pts, axis=1))[:, None]
        views = np.broadcast_to(view, pts.shape)
        grad = [(geo(views, pts + h * e, R) - geo(views, pts - h * e, R)) / (2 * h[:, 0]) for e in np.eye(2)]
        bad_x = (grad[0] < enc.xlo[box] - 1e-5) | (grad[0] > enc.xhi[box] + 1e-5)
        bad_y = (grad[1] < enc.ylo[box] - 1e-5) | (grad[1] > enc.yhi[box] + 1e-5)
        assert not (bad_x | bad_y).any(), (view, lo[box][bad_x | bad_y][:3], pts[bad_x | bad_y][:3])
        assert len(pts) > 5000
        # turning the point about the zone's centre: +R / -R round it, the line's distance from O straight
        a = 1e-6
        turned = [pts @ np.array([[math.cos(t), math.sin(t)], [-math.sin(t), math.cos(t)]]) for t in (a, -a)]
        spin = (geo(views, turned[0], R) - geo(views, turned[1], R)) / (2 * a)
        behind = (np.arctan2(pts[:, 1], pts[:, 0]) - math.atan2(-view[1], -view[0]) + math.pi) % (2 * math.pi)
        kink = np.abs(behind - math.pi) < 1e-3  # both ways as long, where arccos is ill-conditioned
        bad = ((spin < spin_lo[box] - 1e-4) | (spin > spin_hi[box] + 1e-4)) & ~kink
        assert not bad.any(), (view, lo[box][bad][:3], spin[bad][:3], spin_lo[box][bad][:3], spin_hi[box][bad][:3])
        exact = spin_lo == spin_hi
        assert exact.sum() > 50 and (np.abs(spin_lo[exact]) == R).all()  # exactly +-R where one way wraps
        assert np.median(spin_hi - spin_lo) < 0.5 * R  # and not everywhere the widest


def test_the_gradient_enclosure_holds_for_starts_in_a_box_too():
    # geo(p, v) with p anywhere in a small box round each view (as the end of a window's first link is) and v
    # in the boxes: its gradient in v, its turn derivative, and, boxes swapped, its gradient in p
    rng = np.random.default_rng(6)
    for view in (np.array([420.0, 220.0]), np.array([0.0, 250.0]), np.array([-30.0, 300.0]), np.array([170.0, 172.0])):
        lo, hi = _boxes(rng, view, 120)  # the last view's boxes reach into the zone (a start counts as its
                                         # projection on the edge there)
        n = len(lo)
        size = np.exp(rng.uniform(math.log(0.01), math.log(15.0), n))
        starts = _IVec(view[0] - size, view[0] + size, view[1] - size, view[1] + size)
        boxes = _IVec(lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1])
        enc, (spin_lo, spin_hi) = _gradient(starts, R, boxes)
        back, _ = _gradient(boxes, R, starts)
        box = np.repeat(np.arange(n), 12)
        pts = lo[box] + rng.uniform(0, 1, (len(box), 2)) * (hi[box] - lo[box])
        ps = view + (2 * rng.uniform(0, 1, (len(box), 2)) - 1) * size[box, None]
        keep = (np.linalg.norm(pts, axis=1) > R / 2 + 1) & (np.linalg.norm(pts - ps, axis=1) > 1e-3) & \
            (np.linalg.norm(ps, axis=1) > R / 2 + 1)
        behind = (np.arctan2(pts[:, 1], pts[:, 0]) - np.arctan2(-ps[:, 1], -ps[:, 0]) + math.pi) % (2 * math.pi)
        keep &= np.abs(behind - math.pi) > 1e-3  # not where both ways are as long (arccos is ill-conditioned)
        box, pts, ps = box[keep], pts[keep], ps[keep]
        h = 1e-6 * np.maximum(1.0, np.linalg.norm(pts, axis=1))[:, None]
        for _moved, which, e_lo, e_hi in [(pts, "v", (enc.xlo, enc.ylo), (enc.xhi, enc.yhi)),
                                         (ps, "p", (back.xlo, back.ylo), (back.xhi, back.yhi))]:
            for k, e in enumerate(np.eye(2)):
                up, down = (geo(ps, pts + h * e, R), geo(ps, pts - h * e, R)) if which == "v" else \
                    (geo(ps + h * e, pts, R), geo(ps - h * e, pts, R))
                d = (up - down) / (2 * h[:, 0])
                bad = (d < e_lo[k][box] - 1e-5) | (d > e_hi[k][box] + 1e-5)
                assert not bad.any(), (view, which, k, pts[bad][:2], ps[bad][:2])
        a = 1e-6
        turned = [pts @ np.array([[math.cos(t), math.sin(t)], [-math.sin(t), math.cos(t)]]) for t in (a, -a)]
        spin = (geo(ps, turned[0], R) - geo(ps, turned[1], R)) / (2 * a)
        assert not ((spin < spin_lo[box] - 1e-4) | (spin > spin_hi[box] + 1e-4)).any(), view
        assert len(pts) > 4000 and (spin_lo == spin_hi).sum() > 20


def test_the_bound_over_a_box_holds_at_every_clear_window_in_it():
    # the lower bound of F over a box (the mean value forms of F and of its Lagrangian) against F itself at
    # random windows clear of the zone in the box and its corners, for boxes of every size from the whole
    # parameter range down to a thousandth of it, many of them astride the zone's edge; and a box said to
    # hold only windows entering the zone holds no clear one
    rng = np.random.default_rng(11)
    for start, n, sizes, lead in [((420.0, 220.0), 17, (3, 5), False), ((300.0, 320.0), 18, (2, 3), False),
                                  ((-80.0, 360.0), 15, (1, 3), False), ((180.0, 380.0), 19, (4, 5), False),
                                  ((40.0, 320.0), 16, (3, 4), True), ((180.0, 380.0), 19, (2, 3), True)]:
        s = Scenario(start=start)
        for m in sizes:  # the lead windows count the first link too, from the start's heading at the goal
            w = _window(s, start, s.zones[0], n, m, initial_heading(s, s.start) if lead else None)
            k = len(w.root[0])
            root_lo, root_hi = w.root
            span = root_hi - root_lo
            frac = np.exp(rng.uniform(math.log(1e-3), 0.0, (3000, 1))) * rng.uniform(0.2, 1.0, (3000, k))
            near = rng.uniform(0, 1, (3000, k)) * (1 - frac)
            near[:1500, 1] = rng.uniform(0, 0.05, 1500)  # the crossing link ending near the zone's edge
            lo = root_lo + near * span
            hi = lo + frac * span
            bound, inside, _ = _bounds(w, lo, hi)
            corners = np.array(np.meshgrid(*[[0.0, 1.0]] * k)).reshape(k, -1).T  # F is least at a corner of
            where = np.vstack([rng.uniform(0, 1, (16, k)), corners[rng.permutation(len(corners))[:16]]])  # most
            box = np.repeat(np.arange(len(lo)), len(where))                       # small boxes
            x = lo[box] + np.tile(where, (len(lo), 1)) * (hi[box] - lo[box])
            f = _value(w, x, clear=True)
            real = np.isfinite(f)
            assert real.sum() > 10_000 and (real & np.isfinite(bound[box]) & (bound[box] > -5.0)).sum() > 1000
            assert (f[real] >= bound[box][real] - 1e-9).all(), (start, m, (bound[box][real] - f[real]).max())
            assert not (inside[box] & real).any() and inside.sum() > 100, (start, m)


def test_every_window_that_crosses_the_ray_is_in_the_parameter_box():
    # the argument's item 2: random paths of the step vehicle round the zone, clear of it; wherever a link
    # crosses the ray anticlockwise, the window of m links round it has parameters within the root box, and
    # the parameters give back its vertices
    rng = np.random.default_rng(8)
    s = Scenario(start=(180.0, 380.0))
    found = 0
    for m in (1, 2, 3, 4, 5):
        w = _window(s, s.start, s.zones[0], 19, m)
        lo, hi = w.root
        h, L = w.h, w.length
        for k in range(800):
            if k % 2:  # hugging the zone from before the ray
                a0 = w.beta - rng.uniform(0.05, 0.6)
                p = rng.uniform(R, R + 40) * np.array([math.cos(a0), math.sin(a0)])
                heading = a0 + math.pi / 2 + rng.normal(0, 0.3)
                turns = np.clip(rng.normal(L / R, 0.15, 14), -w.max_turn, w.max_turn)
            else:  # through a point of the ray, at any heading that crosses it anticlockwise, any turns
                x = rng.uniform(R, R + 150) * np.array([math.cos(w.beta), math.sin(w.beta)])
                across = w.beta + rng.uniform(0, math.pi)
                turns = rng.uniform(-w.max_turn, w.max_turn, 14)
                before = rng.integers(m + 1)
                heading = across - turns[:before].sum()
                p = x - rng.uniform(0, L) * np.array([math.cos(across), math.sin(across)])
                back = heading + np.concatenate([[0.0], np.cumsum(turns[:before])])[:-1]
                p = p - L * np.column_stack([np.cos(back), np.sin(back)]).sum(0)
            headings = heading + np.concatenate([[0.0], np.cumsum(turns)])
            path = p + L * np.vstack([[0, 0], np.cumsum(np.column_stack([np.cos(headings), np.sin(headings)]), 0)])
            if (segment_point_distance(path[:-1], path[1:], np.zeros((1, 2)))[:, 0] < w.radius).any():
                continue
            rel = (np.arctan2(path[:, 1], path[:, 0]) - w.beta + math.pi) % (2 * math.pi) - math.pi
            for i in range(h, len(path) - 1 - (m - h)):
                d = path[i + 1] - path[i]
                across = d @ np.array([-math.sin(w.beta), math.cos(w.beta)])
                ray = np.array([math.cos(w.beta), math.sin(w.beta)])
                t = -(ray[0] * path[i][1] - ray[1] * path[i][0]) / (ray[0] * d[1] - ray[1] * d[0]) if across else 0
                crossing = np.linalg.norm(path[i] + t * d)  # beyond R + EXTENT the length check excludes it
                if rel[i] < 0 <= rel[i + 1] and across > 0 and crossing <= w.radius + EXTENT:
                    end = path[i + 1]
                    theta = w.beta + rel[i + 1]
                    x = [theta, np.linalg.norm(end), headings[i] - theta - math.pi / 2]
                    x[2] = (x[2] + math.pi) % (2 * math.pi) - math.pi
                    window_turns = {link: turns[i - h + link - 1] if link > h else turns[i - h + link]
                                    for link in w.column}
                    x += [window_turns[link] for link in sorted(w.column, key=w.column.get)]
                    x = np.array(x)
                    assert (lo - 1e-12 <= x).all() and (x <= hi + 1e-12).all(), (m, x, lo, hi)
                    vert = _vertices(w, x[None])
                    assert np.allclose(np.vstack(vert), path[i - h:i - h + m + 1], atol=1e-9)
                    found += 1
    assert found > 1000


def test_the_clearance_gradient_enclosure_holds_its_derivative():
    # dc_j / dx_k for the point a fraction t_j along each link, against central differences at random points
    # of boxes of every size, for windows of 3 and 5 links (every link before, at and after the crossing one)
    rng = np.random.default_rng(3)
    s = Scenario(start=(180.0, 380.0))
    for m in (3, 5):
        w = _window(s, s.start, s.zones[0], 19, m)
        k = m + 2
        root_lo, root_hi = w.root
        span = root_hi - root_lo
        frac = np.exp(rng.uniform(math.log(1e-3), 0.0, (600, 1))) * rng.uniform(0.2, 1.0, (600, k))
        lo = root_lo + rng.uniform(0, 1, (600, k)) * (1 - frac) * span
        hi = lo + frac * span
        fractions = rng.uniform(0, 1, (600, m))
        enc = _clearance_columns(w, fractions, _chain(w, lo, hi), lo, hi)
        box = np.repeat(np.arange(600), 10)
        x = lo[box] + rng.uniform(0, 1, (len(box), k)) * (hi[box] - lo[box])
        t = fractions[box]
        for col in range(k):
            step = np.zeros(k)
            step[col] = 1e-6 * span[col]
            up, down = _clearances(w, _vertices(w, x + step), t), _clearances(w, _vertices(w, x - step), t)
            diff = (up - down) / (2 * step[col])
            for j in range(m):
                d_lo, d_hi = enc[j][col]
                bad = (diff[:, j] < d_lo[box] - 1e-5) | (diff[:, j] > d_hi[box] + 1e-5)
                assert not bad.any(), (m, j, col)


@pytest.mark.slow  # about 10 s
def test_it_never_refutes_a_step_count_that_a_path_achieves():
    # starts round the paper's zone whose fewest steps a judged path achieves: claiming that count impossible
    # would contradict the path. The window argument applies to each (checked), so the search must end on a
    # real window that it cannot refute, not run out of budget
    s = Scenario()
    applied = 0
    for start in [(400.0, 400.0), (420.0, 220.0), (300.0, 320.0), (460.0, 480.0), (-80.0, 360.0), (200.0, 420.0),
                  (480.0, 160.0), (100.0, 400.0)]:
        p = plan(s.with_start(*start), "step-optimum", wrap_work=0)
        steps = p.details["steps"]
        assert p.success
        for m in (3, 4, 5):
            applied += _window(s, start, s.zones[0], steps, m) is not None
            proven, used = wrap_refutes(s, start, steps, 3_000_000, (m,))
            assert not proven, (start, m)
            assert used < 3_000_000, (start, m)
    assert applied >= 18


@pytest.mark.slow
def test_it_proves_a_step_count_the_search_leaves_open():
    # (300, 320): the exact free path to the neighbourhood is 899.932 long, 17.999 steps, so a path of 18 steps
    # would have 0.07 of length to spare round a 49-degree arc of the zone, where chords of 50 lose more. The
    # search over turn sequences leaves the bound at 18; the wrap bound proves it 19, which pursuit's path has
    s = Scenario(start=(300.0, 320.0))
    p = plan(s, "step-optimum")
    assert p.details["steps"] == p.details["steps_lower_bound"] == 19 and p.details["optimal"]
    assert wrap_refutes(s, s.start, 18, 3_000_000)[0]  # the wrap bound alone proves 18 too few
    alone = plan(s, "step-optimum", wrap_work=0)  # without it the reference proves no more, whatever the search
    assert alone.details["steps"] >= 19 and alone.details["steps_lower_bound"] <= 19


def _proves(s, n, m, heading=None):
    w = _window(s, s.start, s.zones[0], n, m, heading)
    return _search(w, 5_000_000)[0]


@pytest.mark.slow  # about 5 s
def test_four_links_or_the_first_link_prove_what_three_cannot():
    # (180, 380): 18.985 steps of exact free length to the neighbourhood; 3 links round the zone cannot show
    # that 19 steps are too few (a window of 3 clear links fits), 4 can, and so can 3 with the first link
    # (headed at the goal it cannot turn onto the free path: it loses 0.16); the reference then proves 20
    s = Scenario(start=(180.0, 380.0))
    heading = initial_heading(s, s.start)
    assert _proves(s, 19, 3) is False and _proves(s, 19, 4) and _proves(s, 19, 3, heading)
    p = plan(s, "step-optimum")
    assert p.details["steps"] == p.details["steps_lower_bound"] == 20 and p.details["optimal"]


@pytest.mark.slow  # about 35 s
def test_the_first_link_proves_where_the_start_heading_costs_the_step():
    # (40, 320), headed at the goal, points into the zone: 15.97 steps of free length, and no window round
    # the zone alone shows 16 too few; with the first link (it must turn 37 degrees, 30 at most) 4 links do
    s = Scenario(start=(40.0, 320.0))
    heading = initial_heading(s, s.start)
    assert _proves(s, 16, 3) is False and _proves(s, 16, 4) is False and _proves(s, 16, 3, heading) is False
    p = plan(s, "step-optimum")  # so the proof is the window of 4 links with the first link
    assert p.details["steps"] == p.details["steps_lower_bound"] == 17 and p.details["optimal"]
    # straight at the free path's first leg the first link loses nothing: no such window
    assert _window(s, s.start, s.zones[0], 16, 4, heading - 0.6) is None


def test_it_does_not_apply_where_either_way_round_is_short_enough():
    # straight behind the zone: both ways round are as long, so a path may take either
    s = Scenario(start=(0.0, 400.0), goal=(0.0, -400.0))
    assert _window(s, s.start, s.zones[0], 20, 3) is None
    # a clear straight line: nothing wraps
    assert _window(Scenario(start=(-500.0, -300.0)), (-500.0, -300.0), Scenario().zones[0], 5, 3) is None
    assert wrap_refutes(s, s.start, 20, 1000) == (False, 0)
