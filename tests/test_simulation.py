"""Closed-loop simulation: the step vehicle's own kinematics, every step judged against the zones' motion,
what each planner is shown, the deadline charged, the JSON of a run, and the command."""

import dataclasses
import importlib.util
import json
import math

import numpy as np
import pytest

import nogo
from conftest import densely_clear
from nogo.cli import main
from nogo.result import judge_paths
from nogo.scenario import builtin_scenario, replace_unchecked
from nogo.simulation import SimulationConfig, simulate
from nogo.simulation import loop as loop_module
from nogo.simulation.batch import fly_many, summarise
from nogo.simulation.follow import lookahead, remainder
from nogo.simulation.snapshot import snapshot
from nogo.zone import Zone

NO_CLOCK = SimulationConfig(deadline=False)


def step_kinematics_hold(scenario, run) -> bool:
    """Every full step one step long and a turn of at most ``max_turn`` from the one before."""
    d = np.diff(run.points, axis=0)[:-1]  # the last step may end at its first event
    lengths = np.linalg.norm(d, axis=1)
    phi = np.arctan2(d[:, 1], d[:, 0])
    turns = np.abs((np.diff(phi) + np.pi) % (2 * np.pi) - np.pi)
    return bool(np.allclose(lengths, scenario.step_length) and (turns <= scenario.max_turn + 1e-9).all())


@pytest.mark.parametrize("method", ["exact", "pursuit", "ps"])
def test_every_planner_reaches_the_paper_goal_on_the_step_vehicle(method):
    if method == "ps":
        pytest.importorskip("casadi")
    s = builtin_scenario("paper")
    run = simulate(s, method, config=NO_CLOCK)
    assert run.success and run.reason == "reached", run.reason
    assert step_kinematics_hold(s, run)
    assert np.allclose(np.diff(run.times)[:-1], s.dt) and 0 < np.diff(run.times)[-1] <= s.dt + 1e-12
    assert densely_clear(s, run.points, run.times)
    there = [np.interp(run.arrival_time, run.times, run.points[:, i]) for i in (0, 1)]
    assert math.dist(there, s.goal) == pytest.approx(s.goal_radius)  # it arrives on the neighbourhood's edge
    assert run.times[-2] < run.arrival_time <= run.times[-1]  # in its last step, flown whole
    fewest = nogo.plan(s, "exact").travel_time - s.goal_radius / s.speed  # no path gets there sooner
    assert run.arrival_time >= fewest - 1e-9


def test_a_planner_blind_to_motion_fails_where_the_predictive_one_reaches():
    pytest.importorskip("casadi")
    s = builtin_scenario("patrol")
    blind = simulate(s, "exact", config=NO_CLOCK)
    seeing = simulate(s, "ps", config=NO_CLOCK)
    assert not blind.success and blind.reason == "entered_zone"
    assert seeing.success and densely_clear(s, seeing.points, seeing.times)


def test_a_pop_up_is_seen_only_once_it_appears():
    s = builtin_scenario("popup")
    pop = next(z for z in s.zones if z.appears_at > 0)
    before = snapshot(s, pop.appears_at - 0.25, np.array(s.start), 0.0, predictive=True)
    after = snapshot(s, pop.appears_at, np.array(s.start), 0.0, predictive=True)
    assert len(before.zones) == len(s.zones) - 1 and len(after.zones) == len(s.zones)
    moving = snapshot(builtin_scenario("patrol"), 1.0, np.array([0.0, 500.0]), 0.5, predictive=False, grow=True)
    patrol = builtin_scenario("patrol").zones[0]
    assert moving.zones[0].center == pytest.approx(patrol.center_at(1.0)) and moving.zones[0].velocity == (0, 0)
    assert moving.zones[0].radius > patrol.radius and moving.start_heading == 0.5
    run = simulate(s, "exact", config=NO_CLOCK)
    assert run.success and densely_clear(s, run.points, run.times)


def test_a_zone_that_appears_on_the_vehicle_is_an_honest_entered_zone():
    s = builtin_scenario("paper")
    free = simulate(s, "exact", config=NO_CLOCK)
    there = [np.interp(0.6, free.times, free.points[:, i]) for i in (0, 1)]
    on_the_way = replace_unchecked(s, zones=(*s.zones, Zone(tuple(there), 60.0, appears_at=0.6)))
    run = simulate(on_the_way, "exact", config=NO_CLOCK)
    assert not run.success and run.reason == "entered_zone"
    assert run.times[-1] == pytest.approx(0.6, abs=1e-9)


class SlowClock:
    """time.perf_counter for the loop: each decision takes ``per`` seconds."""

    def __init__(self, per):
        self.t, self.per, self.calls = 0.0, per, 0

    def __call__(self):
        self.calls += 1
        if self.calls % 2 == 0:  # the call that ends a decision
            self.t += self.per
        return self.t


def test_a_decision_later_than_the_period_is_a_deadline_miss_and_lands_late(monkeypatch):
    s = builtin_scenario("paper")
    monkeypatch.setattr(loop_module, "clock", SlowClock(0.6))  # 3 periods' worth (0.25 s)
    run = simulate(s, "exact")
    # the first decision is made before the start; each later one lands 3 periods on, when the next starts
    assert run.first_decision_seconds == pytest.approx(0.6)
    assert run.deadline_misses == len(run.decision_seconds) > 0
    assert len(run.decision_seconds) == pytest.approx((len(run.points) - 2) / 3, abs=1)
    monkeypatch.setattr(loop_module, "clock", SlowClock(0.1))
    assert simulate(s, "exact").deadline_misses == 0
    monkeypatch.setattr(loop_module, "clock", SlowClock(0.6))
    assert simulate(s, "exact", config=NO_CLOCK).deadline_misses == 0


def test_ps_against_the_clock_follows_its_guess_while_its_plan_is_unfinished(monkeypatch):
    pytest.importorskip("casadi")
    from nogo.simulation import deciders
    followed = []

    def spy(snap, guesses):
        out = clear_guess(snap, guesses)
        followed.append(out is not None)
        return out

    clear_guess = deciders._clear_guess
    monkeypatch.setattr(deciders, "_clear_guess", spy)
    monkeypatch.setattr(deciders, "PS_BUDGET", 1e-6)  # one solve a decision: no plan finishes when it starts
    s = builtin_scenario("popup")
    run = simulate(s, "ps")
    assert run.success and any(followed) and run.failed_decisions > 0
    assert judge_paths(s, [run.points], stop_at_goal=True, times=[run.times])[0].success
    monkeypatch.setattr(deciders, "PS_BUDGET", 0.3)
    followed.clear()
    assert simulate(s, "ps", config=NO_CLOCK).success and not followed  # no clock, no budget: plans finish


def test_the_turn_limited_vehicle_flies_arcs_within_its_turn_radius():
    s = builtin_scenario("paper")
    run = simulate(s, "exact", config=SimulationConfig("turn-limited", deadline=False))
    assert run.success and densely_clear(s, run.points, run.times)
    p = run.points[:-1]
    a, b, c = p[:-2], p[1:-1], p[2:]
    cross = np.abs((b - a)[:, 0] * (c - b)[:, 1] - (b - a)[:, 1] * (c - b)[:, 0])
    curvature = 2 * cross / (np.linalg.norm(b - a, axis=1) * np.linalg.norm(c - b, axis=1)
                             * np.linalg.norm(c - a, axis=1))  # of the circle through three points
    assert curvature.max() <= 1 / s.turning_radius * (1 + 1e-6)


def test_following_a_path_aims_one_step_ahead_on_it():
    path = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    assert lookahead(path, np.array([10.0, 1.0]), 50.0) == pytest.approx([math.sqrt(50**2 - 1) + 10.0, 0.0])
    assert lookahead(path, np.array([99.0, 50.0]), 500.0) == pytest.approx([100.0, 100.0])
    assert remainder(path, np.array([110.0, 40.0]))[0] == pytest.approx([110.0, 40.0])
    assert len(remainder(path, np.array([110.0, 40.0]))) == 2


def test_a_run_as_json_has_the_fields_a_user_reads(capsys):
    assert main(["simulate", "--scenario", "popup", "--method", "exact", "--json", "--no-deadline"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"success", "reason", "points", "times", "decision_seconds", "deadline_misses"} <= set(out)
    assert np.asarray(out["points"]).shape == (len(out["times"]), 2)
    assert set(out["decision_seconds"]) == {"median", "p99", "max"} and out["success"]


@pytest.mark.slow  # two references and four runs: about 8 s
def test_the_batch_form_summarises_over_what_the_reference_solves(capsys, tmp_path):
    pytest.importorskip("casadi")  # the references are PS's
    scenarios = [builtin_scenario(n) for n in ("patrol", "popup")]
    flights = fly_many(scenarios, "exact", config=NO_CLOCK, reference=True)
    summary = summarise(flights)
    assert summary.solvable == 2 and summary.reached == sum(f.run.success for f in flights)
    assert all(f.reference.plan.success and f.reference.time >= f.reference.lower_bound - 1e-9 for f in flights)
    assert main(["simulate", "--threats", "2", "--seed", "3", "--method", "pursuit", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["runs"]) == 2 and out["summary"]["runs"] == 2
    figure = tmp_path / "film.png"
    assert main(["simulate", "--scenario", "patrol", "--method", "pursuit", "--figure", str(figure)]) == 0
    assert figure.stat().st_size > 0


@pytest.mark.parametrize("argv, message", [
    (["--threats", "2", "--scenario", "paper"], "leave out --scenario"),
    (["--method", "step-optimum"], "closed loop"),
    (["--method", "exact", "--n-nodes", "5"], "applies to --method"),
    (["--scenario", "nowhere.toml"], "nowhere"),
])
def test_bad_input_is_one_line_and_exit_two(argv, message, capsys):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


@pytest.mark.slow  # a tiny training first
def test_an_agent_decides_each_step_in_closed_loop(tmp_path):
    pytest.importorskip("stable_baselines3")
    from nogo.rl.config import new_agent_config
    from nogo.rl.train import train
    from test_any_layout import TINY
    agent = train(nogo.Scenario(), new_agent_config("any-layout", seed=2, **TINY), tmp_path / "a.zip")
    s = builtin_scenario("patrol")
    run = simulate(s, "ddpg", {"agent": agent}, NO_CLOCK)
    assert step_kinematics_hold(s, run) or len(run.points) <= 3
    assert len(run.decision_seconds) == len(run.points) - 2 or not run.success
    assert judge_paths(s, [run.points], stop_at_goal=True, times=[run.times])[0].success == run.success
    with pytest.raises(nogo.NogoError):
        simulate(dataclasses.replace(s, speed=150.0), "ddpg", {"agent": agent}, NO_CLOCK)
    if importlib.util.find_spec("casadi") is not None:  # an agent + PS: PS's receding horizon, the same agent
        combined = simulate(s, "ddpg+ps", {"agent": agent})
        assert judge_paths(s, [combined.points], stop_at_goal=True, times=[combined.times])[0].success \
            == combined.success
    from nogo.simulation.deciders import Decider
    decider = Decider("ddpg", {"agent": agent}, s)  # one forward pass: the first action of the agent's rollout
    for t, pos, phi in ((0.0, np.array(s.start), 0.3), (1.5, np.array([100.0, -50.0]), -2.0)):
        snap = snapshot(s, t, pos, phi, predictive=False)
        rolled = nogo.plan_many(snap, pos[None], "ddpg", headings=np.array([phi]), agent=agent, steps=1, force=True)
        assert decider.decide(snap, pos, phi, t) == pytest.approx(rolled[0].details["actions"][0], abs=1e-12)


@pytest.mark.slow  # 4 scenarios, 2 planners and their references, twice: about 12 s
def test_the_moving_reproduction_writes_its_report_and_resumes(tmp_path, monkeypatch, capsys):
    pytest.importorskip("casadi")  # the references are PS's
    from nogo.report import moving
    monkeypatch.setattr(moving, "THREATS", {"quick": 1, "full": 2})
    monkeypatch.setattr(moving, "PLANNERS", ("exact", "pursuit"))
    out = tmp_path / "r"
    assert main(["reproduce", "--moving", "--out", str(out)]) == 0
    report = (out / "moving.md").read_text()
    assert "| exact |" in report and "| pursuit |" in report and "deadline" in report
    results = json.loads((out / "moving.json").read_text())
    assert results["scenarios"] == 4 and set(results["planners"]) == {"exact", "pursuit"}
    assert (out / "moving_popup.png").stat().st_size > 0 and (out / "moving_success_by_speed.png").is_file()
    records = (out / "moving" / "records.jsonl").read_text().splitlines()
    assert len(records) == 4 * 3  # a reference and two planners a scenario
    (out / "moving" / "records.jsonl").write_text("\n".join(records[:-2]) + "\n" + records[-2][:10])  # cut short
    flown = []
    monkeypatch.setattr(moving, "simulate", lambda s, m, o: flown.append((s.name, m)) or simulate(s, m, o))
    assert main(["reproduce", "--moving", "--out", str(out)]) == 0
    assert len(flown) == 2  # only the runs that were lost
    assert main(["reproduce", "--moving", "--scenario", "paper", "--out", str(out)]) == 2


@pytest.mark.parametrize("method", ["exact", "pursuit", pytest.param("ps", marks=pytest.mark.slow)])
def test_a_zone_passing_over_the_goal_leaves_every_planner_deciding(method):
    if method == "ps":
        pytest.importorskip("casadi")
    s = builtin_scenario("paper")
    sweeper = Zone((s.goal[0] - 300.0, s.goal[1]), 80.0, velocity=(100.0, 0.0))  # over the goal at 2.2-3.8 s
    crossing = replace_unchecked(s, zones=(*s.zones, sweeper))
    run = simulate(crossing, method, config=NO_CLOCK)
    assert run.reason in ("reached", "entered_zone", "not_reached")
    assert judge_paths(crossing, [run.points], stop_at_goal=True, times=[run.times])[0].success == run.success
