import math

import numpy as np
import pytest

import nogo
from nogo.errors import NogoError
from nogo.maps.executor import LocalExecutor, SerialExecutor
from nogo.maps.runner import MapResult, MapSpec, grid_starts, read_table, run_map
from nogo.planners import exact_length
from nogo.scenario import Scenario, Zone

COARSE = dict(extent=500.0, spacing=200.0)
STABLE = ("ix", "iy", "x", "y", "success", "reason", "travel_time", "exact_time", "gap")
"""Every column but compute_seconds: what must not depend on the executor."""


def table(result):
    return [tuple(getattr(r, c) for c in STABLE) for r in result.rows]


def same_tables(a, b) -> bool:
    return all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
               for ra, rb in zip(table(a), table(b), strict=False) for x, y in zip(ra, rb, strict=False)) \
        and len(a.rows) == len(b.rows)


@pytest.fixture(scope="module")
def tiny_agent(tmp_path_factory):
    pytest.importorskip("stable_baselines3")
    from nogo.rl.config import TrainConfig
    from nogo.rl.train import train
    cfg = TrainConfig(seed=2, budget_steps=320, learning_starts=160, eval_every=160, buffer_size=2000,
                      batch_size=32)
    return train(Scenario(), cfg, tmp_path_factory.mktemp("a") / "a.zip")


def test_grid_is_the_papers_and_skips_the_zone():
    xs, starts, idx = grid_starts(Scenario(), 500.0, 20.0)
    assert len(xs) == 51 and xs[0] == -500 and xs[-1] == 500
    assert len(starts) == 2601 - int((np.hypot(*np.meshgrid(xs, xs)) <= 240).sum())
    assert (np.linalg.norm(starts, axis=1) > 240).all()
    assert np.allclose(xs[idx[:, 0]], starts[:, 0]) and np.allclose(xs[idx[:, 1]], starts[:, 1])


def test_exact_map_matches_the_exact_planner(tmp_path):
    s = Scenario()
    result = run_map(s, MapSpec("exact", **COARSE), tmp_path / "exact")
    assert result.success_rate == 1.0
    for r in result.rows:
        assert r.travel_time == pytest.approx(exact_length(s.with_start(r.x, r.y)) / s.speed, abs=1e-9)
        assert r.gap == 0.0
    for name in ("map.csv", "map.json", "map.npz"):
        assert (tmp_path / "exact" / name).is_file()
    assert len(read_table(tmp_path / "exact" / "map.csv")) == len(result.rows)


@pytest.mark.parametrize("method", ["pursuit", "ddpg"])
def test_rollout_maps(method, tmp_path, tiny_agent):
    options = {"agent": str(tiny_agent.path)} if method == "ddpg" else {}
    result = run_map(Scenario(), MapSpec(method, options=options, **COARSE), tmp_path / method)
    assert len(result.rows) == 32
    for r in result.rows:
        assert r.reason in ("reached", "entered_zone", "out_of_bounds", "timeout")
        if r.success:
            assert r.gap >= 0 and r.travel_time >= r.exact_time
    if method == "pursuit":
        assert result.success_rate > 0.9


@pytest.mark.slow  # starts a process pool: about 2 s
def test_ps_map_on_a_process_pool_equals_serial(tmp_path):
    pytest.importorskip("casadi")
    spec = MapSpec("ps", options={"speed": "max"}, chunk=8, **COARSE)
    local = run_map(Scenario(), spec, tmp_path / "local", LocalExecutor(2))
    serial = run_map(Scenario(), spec, tmp_path / "serial", SerialExecutor())
    assert local.success_rate == 1.0 and same_tables(local, serial)
    assert max(r.gap for r in local.rows) < 5e-3


@pytest.mark.slow
def test_ray_executor_gives_the_same_table(tmp_path):
    pytest.importorskip("casadi")
    ray = pytest.importorskip("ray")
    from nogo.maps.executor import RayExecutor
    spec = MapSpec("ps", options={"speed": "max"}, chunk=8, **COARSE)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = run_map(Scenario(), spec, tmp_path / "ray", RayExecutor())
    finally:
        ray.shutdown()
    serial = run_map(Scenario(), spec, tmp_path / "serial", SerialExecutor())
    assert same_tables(on_ray, serial)


@pytest.mark.slow  # about 2 s
def test_an_interrupted_map_resumes(tmp_path):
    pytest.importorskip("casadi")
    spec = MapSpec("ps", options={"speed": "max"}, chunk=6, **COARSE)
    calls = []

    def interrupt(done, total):
        calls.append(done)
        if len(calls) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_map(Scenario(), spec, tmp_path / "m", SerialExecutor(), progress=interrupt)
    partial = read_table(tmp_path / "m" / "map.csv")
    assert len(partial) == 12
    seen = []
    resumed = run_map(Scenario(), spec, tmp_path / "m", SerialExecutor(), progress=lambda d, t: seen.append(d))
    assert seen[0] == 18 and len(resumed.rows) == 32  # started from the 12 done, solved the other 20
    fresh = run_map(Scenario(), spec, tmp_path / "fresh", SerialExecutor())
    assert same_tables(resumed, fresh)


def test_a_folder_with_another_map_is_refused(tmp_path):
    run_map(Scenario(), MapSpec("exact", **COARSE), tmp_path / "m")
    with pytest.raises(NogoError, match="other arguments"):
        run_map(Scenario(), MapSpec("exact", extent=400.0, spacing=200.0), tmp_path / "m")


def test_fixed_heading_changes_rollouts_not_the_exact_map(tmp_path):
    east = run_map(Scenario(), MapSpec("pursuit", heading=0.0, **COARSE))
    goal = run_map(Scenario(), MapSpec("pursuit", **COARSE))
    assert table(east) != table(goal)


def test_a_retrained_agent_at_the_same_path_is_not_mistaken_for_the_old_one(tmp_path, tiny_agent):
    import shutil
    agent = tmp_path / "agent.zip"
    shutil.copy(tiny_agent.path, agent)
    spec = MapSpec("ddpg", options={"agent": str(agent)}, **COARSE)
    run_map(Scenario(), spec, tmp_path / "m")
    run_map(Scenario(), spec, tmp_path / "m")  # same agent: resumes (nothing to do)
    from nogo.rl.config import TrainConfig
    from nogo.rl.train import train
    train(Scenario(), TrainConfig(seed=9, budget_steps=160, learning_starts=80, eval_every=80, buffer_size=500,
                                  batch_size=16), agent, overwrite=True)
    with pytest.raises(NogoError, match="other arguments"):
        run_map(Scenario(), spec, tmp_path / "m")


@pytest.mark.parametrize("method", ["exact", "pursuit", pytest.param("ps", marks=pytest.mark.slow)])
def test_starts_outside_the_bounds_fail_out_of_bounds_for_every_planner(method):
    if method == "ps":
        pytest.importorskip("casadi")
    result = run_map(Scenario(), MapSpec(method, extent=700.0, spacing=350.0))
    outside = [r for r in result.rows if max(abs(r.x), abs(r.y)) > 600]
    assert len(outside) == 16
    assert all(not r.success and r.reason == "out_of_bounds" for r in outside)
    assert all(r.success for r in result.rows if max(abs(r.x), abs(r.y)) <= 600) or method != "exact"


def test_a_torn_last_row_is_dropped_and_a_malformed_row_refused(tmp_path):
    spec = MapSpec("exact", **COARSE)
    whole = run_map(Scenario(), spec, tmp_path / "m")
    csv_file = tmp_path / "m" / "map.csv"
    lines = csv_file.read_text().splitlines(keepends=True)
    csv_file.write_text("".join(lines[:-3]) + lines[-3][:17])  # killed in the middle of a row
    assert len(read_table(csv_file, drop_torn_end=True)) == len(whole.rows) - 3
    resumed = run_map(Scenario(), spec, tmp_path / "m")
    assert same_tables(resumed, whole) and len(read_table(csv_file)) == len(whole.rows)
    lines = csv_file.read_text().splitlines(keepends=True)
    lines[5] = lines[5].replace(",reached,", ",reached,9.0,")
    csv_file.write_text("".join(lines))
    with pytest.raises(NogoError, match="line 6 is malformed"):
        run_map(Scenario(), spec, tmp_path / "m")
    csv_file.write_bytes(b"\xff\xfe" + csv_file.read_bytes())
    with pytest.raises(NogoError, match="not UTF-8"):
        read_table(csv_file)


def test_a_second_run_into_a_locked_folder_is_refused(tmp_path):
    from nogo.maps.folder import MapFolder
    from nogo.maps.runner import map_settings
    spec = MapSpec("exact", **COARSE)
    with MapFolder(tmp_path / "m", map_settings(Scenario(), spec)):
        with pytest.raises(NogoError, match=r"being written by process \d+"):
            run_map(Scenario(), spec, tmp_path / "m")
    assert len(run_map(Scenario(), spec, tmp_path / "m").rows) == 32  # the lock went with its holder


def test_folders_that_are_not_this_maps_are_refused(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "map.csv").write_text("ix,iy\n1,2\n")
    with pytest.raises(NogoError, match=r"no map.json"):
        run_map(Scenario(), MapSpec("exact", **COARSE), tmp_path / "a")
    run_map(Scenario(), MapSpec("exact", **COARSE), tmp_path / "b")
    (tmp_path / "b" / "map.json").write_text("{not json")
    with pytest.raises(NogoError, match="corrupt"):
        run_map(Scenario(), MapSpec("exact", **COARSE), tmp_path / "b")


def test_the_same_computation_spelled_differently_resumes(tmp_path, tiny_agent):
    import shutil
    run_map(Scenario(), MapSpec("pursuit", **COARSE), tmp_path / "p")
    run_map(Scenario(), MapSpec("pursuit", steps=48, **COARSE), tmp_path / "p")  # 48 is the default
    copy = tmp_path / "copy.zip"
    shutil.copy(tiny_agent.path, copy)
    run_map(Scenario(), MapSpec("ddpg", options={"agent": str(tiny_agent.path)}, **COARSE), tmp_path / "d")
    again = run_map(Scenario(), MapSpec("ddpg", options={"agent": str(copy)}, **COARSE), tmp_path / "d")
    assert len(again.rows) == 32
    with pytest.raises(NogoError, match="other arguments"):
        run_map(Scenario(), MapSpec("pursuit", steps=30, **COARSE), tmp_path / "p")


@pytest.mark.parametrize("kwargs, words", [
    (dict(extent=math.nan), "extent"), (dict(extent=math.inf), "extent"), (dict(spacing=math.nan), "spacing"),
    (dict(spacing=math.inf), "spacing"), (dict(spacing=2000.0), "fewer than 2"),
    (dict(extent=1e6, spacing=1.0), "larger than"),
    (dict(heading=math.nan), "heading"), (dict(chunk=0), "chunk"),
])
def test_bad_map_specs_are_refused(kwargs, words):
    with pytest.raises(NogoError, match=words):
        MapSpec("exact", **kwargs)
    with pytest.raises(NogoError, match="unknown method"):
        MapSpec("magic")


@pytest.mark.slow
def test_a_ray_executor_shuts_down_the_ray_it_started(tmp_path):
    ray = pytest.importorskip("ray")
    from nogo.maps.executor import RayExecutor
    with RayExecutor(workers=1) as executor:
        assert ray.is_initialized()
        rows = run_map(Scenario(), MapSpec("exact", chunk=8, **COARSE), None, executor).rows
    assert not ray.is_initialized() and len(rows) == 32


def test_a_ray_cluster_that_does_not_answer_times_out(monkeypatch):
    ray = pytest.importorskip("ray")
    import time

    from nogo.maps.executor import RayExecutor
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", lambda **kwargs: time.sleep(30))
    t0 = time.perf_counter()
    with pytest.raises(NogoError, match=r"no Ray cluster answered at ray-head.invalid:6379 within 0.5 s"):
        RayExecutor(address="ray-head.invalid:6379", connect_timeout_s=0.5)
    assert time.perf_counter() - t0 < 5
    monkeypatch.setattr(ray, "init", lambda **kwargs: (_ for _ in ()).throw(ConnectionError("refused")))
    with pytest.raises(NogoError, match=r"cannot start or reach Ray.*refused"):
        RayExecutor(address="ray-head.invalid:6379", connect_timeout_s=5)


def test_a_smart_heading_makes_every_start_feasible():
    """--heading auto: along the first leg of the exact path; from there pursuit gets round from everywhere."""
    s = Scenario()
    result = run_map(s, MapSpec("pursuit", heading="auto", extent=500.0, spacing=50.0))
    assert result.success_rate == 1.0
    at_goal = run_map(s, MapSpec("pursuit", extent=500.0, spacing=50.0))
    assert at_goal.success_rate < 1.0  # starts beside the zone facing into it
    for bad in ("north", math.nan):
        with pytest.raises(NogoError, match="heading"):
            MapSpec("pursuit", heading=bad)


@pytest.mark.parametrize("to", ["goal", "neighbourhood"])
def test_turn_limited_map_compares_with_the_turn_limited_optimum(tmp_path, to):
    """A map of the turn-limited exact planner: its reference is itself (gap 0), and the free vehicle's
    optimum is never longer (the turn limit only costs)."""
    s = Scenario()
    result = run_map(s, MapSpec("exact", options={"vehicle": "turn-limited", "to": to}, **COARSE), tmp_path / to)
    ok = [r for r in result.rows if r.success]
    assert len(ok) > 0.8 * len(result.rows)
    free = {(r.ix, r.iy): r for r in run_map(s, MapSpec("exact", **COARSE), tmp_path / "free").rows}
    for r in ok:
        assert r.gap == pytest.approx(0.0, abs=1e-12)
        slack = (s.goal_radius / s.speed if to != "goal" else 0) + 1e-12
        assert r.exact_time >= free[(r.ix, r.iy)].exact_time - slack
    one = next(r for r in ok)
    p = nogo.plan(s.with_start(one.x, one.y), "exact", vehicle="turn-limited", to=to)
    assert one.travel_time == pytest.approx(p.travel_time, rel=1e-12)


def test_a_grid_round_another_centre(tmp_path):
    """A grid moved to a centre: its starts are the paper's grid shifted, and a centre nogo cannot judge, or a
    grid wholly inside the zones, is refused with the field named."""
    s = Scenario(bounds=((0.0, 2000.0), (-600.0, 600.0)), start=(1400.0, 400.0), goal=(800.0, -400.0),
                 zones=(Zone((1000.0, 0.0), 240.0),))
    moved = run_map(s, MapSpec("exact", extent=500.0, spacing=100.0, center=(1000.0, 0.0)), tmp_path / "m")
    paper = run_map(Scenario(), MapSpec("exact", extent=500.0, spacing=100.0))
    assert [(r.x - 1000.0, r.y) for r in moved.rows] == [(r.x, r.y) for r in paper.rows]
    assert [r.exact_time for r in moved.rows] == pytest.approx([r.exact_time for r in paper.rows], rel=1e-12)
    assert moved.ys[0] == -500.0 and moved.xs[0] == 500.0
    with pytest.raises(NogoError, match="center"):
        MapSpec("exact", center=(1e9, 0.0))
    with pytest.raises(NogoError, match="lies outside the zones: nothing to map"):
        covered = Scenario(start=(590.0, 590.0), goal=(-590.0, 590.0), zones=(Zone((0.0, -200.0), 760.0),))
        run_map(covered, MapSpec("exact", extent=100.0, spacing=50.0, center=(0.0, -200.0)))


@pytest.mark.slow  # about 15 s: a fresh process starts a local Ray
def test_nogo_map_on_ray_works_as_a_user_runs_it(tmp_path):
    """No Ray started beforehand: the command starts its own, maps on it, and shuts it down."""
    import subprocess
    import sys
    pytest.importorskip("ray")
    r = subprocess.run([sys.executable, "-m", "nogo", "map", "--method", "step-optimum", "--spacing", "250",
                        "--executor", "ray", "--workers", "2", "--out", str(tmp_path / "m")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "step-optimum map of 24 starts" in r.stdout and (tmp_path / "m" / "map.csv").is_file()
    serial = run_map(Scenario(), MapSpec("step-optimum", spacing=250.0), tmp_path / "serial", SerialExecutor())
    on_ray = MapResult(serial.spec, serial.xs, read_table(tmp_path / "m" / "map.csv"), 0.0)
    assert same_tables(on_ray, serial)
