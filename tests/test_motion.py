"""Zones that move and appear: the scenario fields, and the judge's exact test against a brute force."""

import math

import numpy as np
import pytest

from nogo.errors import ScenarioError
from nogo.geometry import ZONE_TOLERANCE, disc_entry_t
from nogo.motion import moving_disc_entry_t, segment_times
from nogo.result import judge_path, judge_paths
from nogo.scenario import Scenario, Zone, load_scenario, scenario_from_dict


def brute_entry(p0, p1, t0, t1, c, v, r, a, samples=2001):
    """Per segment, the first fraction at which it is inside its moving zone: the distance computed afresh at
    dense samples, a ternary search of it where no sample is inside, then bisection; nan where the closest
    approach is too near the edge to call."""
    limit = r - ZONE_TOLERANCE

    def distance(s):  # s: (n,) or (n, k)
        s = np.asarray(s, dtype=float)
        s2 = s if s.ndim == 2 else s[:, None]
        t = t0[:, None] + s2 * (t1 - t0)[:, None]
        x = p0[:, 0, None] + s2 * (p1 - p0)[:, 0, None] - (c[:, 0, None] + v[:, 0, None] * t)
        y = p0[:, 1, None] + s2 * (p1 - p0)[:, 1, None] - (c[:, 1, None] + v[:, 1, None] * t)
        d = np.hypot(x, y)
        return d if s.ndim == 2 else d[:, 0]

    span = t1 - t0
    begin = np.where(t0 >= a, 0.0, np.clip((a - t0) / span, 0.0, 1.0))
    grid = begin[:, None] + np.linspace(0.0, 1.0, samples)[None, :] * (1.0 - begin)[:, None]
    d = distance(grid)
    inside = d < limit[:, None]
    first = np.where(inside.any(axis=1), inside.argmax(axis=1), -1)
    lo, hi = begin.copy(), np.ones_like(begin)  # ternary search of the convex distance
    for _ in range(120):
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        closer = distance(m1) < distance(m2)
        lo, hi = np.where(closer, lo, m1), np.where(closer, m2, hi)
    best = distance(lo)
    out = np.full(len(p0), np.inf)
    unsure = np.abs(best - limit) < 1e-7 * np.maximum(1.0, limit)
    at_begin = first == 0
    out[at_begin] = begin[at_begin]
    unsure |= at_begin & (np.abs(d[:, 0] - limit) < 1e-7 * np.maximum(1.0, limit))
    enters = ~at_begin & ((first > 0) | (best < limit))
    left = np.where(first > 0, grid[np.arange(len(p0)), np.maximum(first - 1, 0)], begin)
    right = np.where(first > 0, grid[np.arange(len(p0)), np.maximum(first, 0)], lo)
    for _ in range(100):
        mid = (left + right) / 2
        inner = distance(mid) < limit
        left, right = np.where(inner, left, mid), np.where(inner, mid, right)
    out[enters] = right[enters]
    out[t1 < a] = np.inf
    out[unsure] = np.nan
    return out


def test_the_exact_test_agrees_with_a_brute_force_on_10000_random_moving_segments():
    rng = np.random.default_rng(7)
    n = 10_000
    p0, p1 = rng.uniform(-100, 100, (n, 2)), rng.uniform(-100, 100, (n, 2))
    t0 = rng.uniform(0, 5, n)
    t1 = t0 + rng.uniform(0.01, 2, n)
    v = rng.uniform(-200, 200, (n, 2))
    r = rng.uniform(5, 80, n)
    middle = (t0 + t1) / 2
    c = (p0 + p1) / 2 + rng.uniform(-90, 90, (n, 2)) - v * middle[:, None]  # near the segment halfway
    a = np.where(rng.uniform(size=n) < 0.5, rng.uniform(0, 8, n), 0.0)
    exact = np.array([moving_disc_entry_t(p0[i], p1[i], [t0[i]], [t1[i]], c[i], v[i], r[i], a[i])[0]
                      for i in range(n)])
    brute = np.concatenate([brute_entry(p0[i:i + 1000], p1[i:i + 1000], t0[i:i + 1000], t1[i:i + 1000],
                                        c[i:i + 1000], v[i:i + 1000], r[i:i + 1000], a[i:i + 1000])
                            for i in range(0, n, 1000)])
    sure = ~np.isnan(brute)
    both_inf = np.isinf(exact) & np.isinf(brute)
    finite = np.isfinite(exact) & np.isfinite(brute)
    diff = np.subtract(exact, brute, out=np.zeros(n), where=finite)
    close = both_inf | (finite & (np.abs(diff) <= 1e-9))
    assert (close | ~sure).all(), np.flatnonzero(~close & sure)[:5]
    assert sure.sum() >= n - 20 and np.isfinite(brute[sure]).sum() > 3000 and np.isinf(brute[sure]).sum() > 1000


def test_a_zone_that_neither_moves_nor_appears_is_the_static_test_in_its_own_frame():
    rng = np.random.default_rng(3)
    p0, p1 = rng.uniform(-100, 100, (500, 2)), rng.uniform(-100, 100, (500, 2))
    t0 = rng.uniform(0, 3, 500)
    moving = moving_disc_entry_t(p0, p1, t0, t0 + 1, (10.0, -5.0), (0.0, 0.0), 40.0)
    r = 40.0 - ZONE_TOLERANCE
    static = disc_entry_t(p0[:, 0], p0[:, 1], p1[:, 0], p1[:, 1], 10.0, -5.0, r, r)
    assert (np.isinf(moving) == np.isinf(static)).all() and np.isfinite(static).sum() > 100
    np.testing.assert_allclose(moving[np.isfinite(static)], static[np.isfinite(static)], rtol=0, atol=1e-12)


def test_a_head_on_zone_is_met_where_the_closed_form_says():
    """The vehicle at 200 along +x from the origin, a zone of radius 100 from (1000, 0) at 200 along -x: the
    gap of 900 closes at 400 a second, so they meet at 2.25 s, 450 along."""
    s = Scenario(start=(0.0, 0.0), goal=(1400.0, 0.0), bounds=((-100.0, 1500.0), (-500.0, 500.0)),
                 zones=(Zone((1000.0, 0.0), 100.0, velocity=(-200.0, 0.0)),))
    v = judge_path(s, np.array([[0.0, 0.0], [1400.0, 0.0]]))
    # the judge's edge is radius - ZONE_TOLERANCE: the gap to close is 900 + ZONE_TOLERANCE
    assert v.reason == "entered_zone" and v.point[0] == pytest.approx(450.0 + ZONE_TOLERANCE / 2, abs=1e-9)
    # the same zone static: met at its t = 0 place, 900 along; gone by the time a slow path comes
    static = Scenario(**{**s.__dict__, "zones": (Zone((1000.0, 0.0), 100.0),)})
    assert judge_path(static, np.array([[0.0, 0.0], [1400.0, 0.0]])).point[0] == pytest.approx(900.0, abs=1e-5)
    away = Scenario(**{**s.__dict__, "zones": (Zone((1000.0, 0.0), 100.0, velocity=(0.0, 400.0)),)})
    assert judge_path(away, np.array([[0.0, 0.0], [1400.0, 0.0]])).success  # it has left by 4.5 s, when we pass


def test_a_zone_that_appears_on_the_vehicle_is_entered_when_it_appears():
    s = Scenario(start=(0.0, 0.0), goal=(1000.0, 0.0), bounds=((-100.0, 1100.0), (-500.0, 500.0)),
                 zones=(Zone((0.0, 0.0), 80.0, appears_at=0.2),))  # on the start: the vehicle is 40 along by then
    v = judge_path(s, np.array([[0.0, 0.0], [1000.0, 0.0]]))
    assert v.reason == "entered_zone" and v.point[0] == pytest.approx(40.0)
    late = Scenario(**{**s.__dict__, "zones": (Zone((0.0, 0.0), 80.0, appears_at=0.5),)})
    assert judge_path(late, np.array([[0.0, 0.0], [1000.0, 0.0]])).success  # 100 along: out of reach


def test_the_judge_never_passes_a_path_through_a_moving_zone():
    rng = np.random.default_rng(11)
    zones = tuple(Zone(tuple(rng.uniform(-300, 300, 2)), float(rng.uniform(40, 120)),
                       velocity=tuple(rng.uniform(-150, 150, 2)), appears_at=float(rng.choice([0.0, 1.0, 2.5])))
                  for _ in range(4))
    s = Scenario(start=(-550.0, -550.0), goal=(550.0, 550.0), zones=zones)
    paths = [np.vstack([s.start, *rng.uniform(-550, 550, (3, 2)), s.goal]) for _ in range(400)]
    verdicts = judge_paths(s, paths, stop_at_goal=False)
    checked = 0
    for pts, verdict in zip(paths, verdicts, strict=True):
        times = segment_times(pts, s.speed)
        dense_t = np.linspace(0, times[-1], 20_000)
        dense = np.column_stack([np.interp(dense_t, times, pts[:, k]) for k in (0, 1)])
        inside = any(((np.hypot(*(dense - (np.array(z.center) + np.outer(dense_t, z.velocity))).T)
                       < z.radius - 1e-3) & (dense_t >= z.appears_at)).any() for z in zones)
        if inside:
            checked += 1
            assert not verdict.success
    assert checked > 100


def test_plans_are_timed_by_their_own_times_where_they_have_them():
    pts = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    np.testing.assert_allclose(segment_times(pts, 50.0), [0.0, 2.0, 4.0])
    np.testing.assert_allclose(segment_times(pts, 50.0, np.array([1.0, 2.0, 6.0])), [0.0, 1.0, 5.0])
    np.testing.assert_allclose(segment_times(pts, 50.0, np.array([0.0, 2.0, 1.0])), [0.0, 2.0, 4.0])  # unsound


def test_scenario_files_take_the_motion_and_name_a_bad_field(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text('start = [-500.0, 0.0]\ngoal = [500.0, 0.0]\n[[zones]]\ncenter = [0.0, 300.0]\nradius = 100.0\n'
                 'velocity = [0.0, -100.0]\n[[zones]]\ncenter = [300.0, 0.0]\nradius = 50.0\nappears_at = 1.5\n')
    s = load_scenario(f)
    assert s.zones[0].velocity == (0.0, -100.0) and s.zones[1].appears_at == 1.5 and all(z.dynamic for z in s.zones)
    assert scenario_from_dict(s.to_dict()) == s
    assert "velocity" not in Scenario().to_dict()["zones"][0]  # a static zone's table is as before
    assert s.zones[0].center_at(2.0) == (0.0, 100.0)
    bad = [({"velocity": [math.inf, 0.0]}, r"zones\[0\]\.velocity"), ({"appears_at": -1.0}, r"zones\[0\]\.appears_at"),
           ({"velocity": [1.0]}, r"zones\[0\]\.velocity"), ({"velocty": [1.0, 0.0]}, "did you mean 'velocity'")]
    for extra, field in bad:
        with pytest.raises(ScenarioError, match=field):
            scenario_from_dict({"zones": [{"center": [0.0, 0.0], "radius": 240.0, **extra}]})
    with pytest.raises(ScenarioError, match=r"start.*inside zones\[0\]"):  # a zone on the start at time 0
        Scenario(start=(0.0, 0.0), zones=(Zone((0.0, 0.0), 50.0, velocity=(100.0, 0.0)),))
    Scenario(start=(0.0, 0.0), zones=(Zone((0.0, 0.0), 50.0, appears_at=1.0),))  # it appears later: judged then
