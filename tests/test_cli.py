import json
import os
import subprocess
import sys

import pytest

import nogo
from nogo.cli import main

PAPER_LENGTH = 1053.497485530459


def run_cli(*args):
    """The real command, as a user runs it (a fresh process)."""
    return subprocess.run([sys.executable, "-m", "nogo", *args], capture_output=True, text=True,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})


@pytest.fixture
def cli(capsys):
    """The command run in this process (argparse's own errors exit through SystemExit): what ``run_cli``
    returns, without a fresh interpreter's second of start-up."""
    def run(*args):
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
        out = capsys.readouterr()
        return subprocess.CompletedProcess(["nogo", *args], code, out.out, out.err)
    return run


def test_plan_json_has_the_documented_fields(capsys):
    assert main(["plan", "--method", "exact", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("method", "success", "reason", "length", "travel_time", "compute_seconds", "points"):
        assert key in out
    assert out["method"] == "exact" and out["success"] and out["reason"] == "reached"
    assert abs(out["length"] - PAPER_LENGTH) < 1e-9 and abs(out["travel_time"] - 5.26749) < 1e-5
    assert out["points"][0] == [400.0, 400.0] and out["points"][-1] == [-200.0, -400.0]


def test_plan_turn_limited_json_names_vehicle_end_and_own_optimum(capsys):
    assert main(["plan", "--vehicle", "turn-limited", "--to", "neighbourhood", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["vehicle"] == "turn-limited" and out["to"] == "neighbourhood" and out["success"]
    assert out["own_exact_length"] == pytest.approx(1003.9325562849, abs=1e-6) == pytest.approx(out["length"])
    assert main(["plan", "--method", "pursuit", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["vehicle"] == "step" and out["to"] == "neighbourhood"


@pytest.mark.parametrize("args, text", [
    (["--heading", "0"], "--heading: the free vehicle"),
    (["--heading", "nan", "--vehicle", "turn-limited"], "start_heading"),
    (["--scenario", "three_zones", "--vehicle", "turn-limited"], "turn_radius"),
    (["--vehicle", "bike"], "vehicle must be one of"),
    (["--method", "ps", "--vehicle", "turn-limited", "--speed", "max"], "speed"),
])
def test_plan_turn_limited_bad_input_is_one_line_and_exit_2(args, text, cli):
    if "ps" in args:
        pytest.importorskip("casadi")  # without it the error is that it is missing
    r = cli("plan", *args)
    assert r.returncode == 2 and text in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_plan_text_names_what_a_gap_or_a_proof_means(cli):
    pytest.importorskip("casadi")
    r = cli("plan", "--method", "ps", "--heading", "0.785")  # the free vehicle, its first velocity pinned
    assert r.returncode == 0 and "start heading pinned; the free exact path turns at once" in r.stdout
    assert "pinned" not in cli("plan", "--method", "ps", "--heading", "auto").stdout  # along the first leg
    r = cli("plan", "--method", "step-optimum", "--steps", "20")  # 21 steps needed (1003.497 / 50 = 20.07)
    assert "infeasible (proven: it needs more steps than allowed)" in r.stdout and "gap +nan" not in r.stdout
    r = cli("plan", "--method", "step-optimum", "--start", "240", "100")
    assert "infeasible (proven: every turn sequence fails)" in r.stdout


def test_plan_text_compares_a_plan_only_with_optima_to_its_own_end(cli):
    """A rollout stops at the goal's neighbourhood: its gap is to the optimum to the neighbourhood (and in
    steps to its own vehicle's), never to the time to the goal itself, which it need not reach (that printed
    -0.3320 % for the 21-step pursuit path); a plan to the goal keeps its gap to the goal."""
    text = cli("plan", "--method", "pursuit").stdout
    exact = next(line for line in text.splitlines() if line.strip().startswith("exact optimum"))
    assert "gap" not in exact and "ends at its neighbourhood" in exact
    assert "free vehicle to the neighbourhood (r = 50): exact 5.017487 s (gap +4.6340 %)" in text
    assert "optimum 21 steps (proven): optimal (proven)" in text
    text = cli("plan", "--method", "exact", "--vehicle", "turn-limited", "--to", "neighbourhood").stdout
    assert "ends at its neighbourhood" in text and "to the neighbourhood: exact 1003.932556 long" in text
    assert "exact optimum 1053.497486 long, 5.267487 s (gap +0.0000 %)" in cli("plan", "--method", "exact").stdout


def test_map_summary_names_what_a_rollouts_gap_is_against(cli, tmp_path):
    """Every map's summary names the optimum its gap is to: a rollout's, the free vehicle's time to the
    neighbourhood (its own vehicle's optimum is in steps); a path's, its own vehicle's to its end."""
    r = cli("map", "--method", "pursuit", "--spacing", "250", "--out", str(tmp_path / "p"))
    assert r.returncode == 0 and "median gap to the free vehicle's exact time to the neighbourhood" in r.stdout
    r = cli("map", "--method", "exact", "--spacing", "250", "--out", str(tmp_path / "e"))
    assert r.returncode == 0 and "median gap to the free vehicle's exact time to the goal 0.000 %, worst 0.000 %" \
        in r.stdout
    r = cli("map", "--method", "exact", "--vehicle", "turn-limited", "--spacing", "250", "--out", str(tmp_path / "t"))
    assert r.returncode == 0 and "median gap to the turn-limited vehicle's exact time to the goal 0.000 %" in r.stdout


def test_plan_text_and_plot(tmp_path, capsys):
    png = tmp_path / "p.png"
    assert main(["plan", "--start", "-500", "300", "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "success       yes" in text and "gap +0.0000 %" in text
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_plan_with_a_scenario_file(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('name = "straight"\nstart = [500.0, -400.0]\n')
    assert main(["plan", "--scenario", str(f), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scenario"] == "straight" and abs(out["length"] - 700.0) < 1e-9


def test_plan_keeps_to_bounds_that_cut_a_zone_and_says_what_it_cannot_prove(tmp_path, cli):
    """A zone over the top bound: the free exact path goes under it (the way over leaves the bounds); the
    turn-limited one too, printed as the shortest found, not proven (JSON: own_exact_proven false)."""
    f = tmp_path / "top.toml"
    f.write_text('start = [-400.0, 500.0]\ngoal = [400.0, 500.0]\nstart_heading = 0.0\n'
                 '[[zones]]\ncenter = [0.0, 450.0]\nradius = 240.0\n')
    r = cli("plan", "--scenario", str(f))
    assert r.returncode == 0 and "success       yes (reached)" in r.stdout and "exact optimum 1013.56" in r.stdout
    r = cli("plan", "--scenario", str(f), "--vehicle", "turn-limited")
    assert r.returncode == 0 and "success       yes (reached)" in r.stdout
    assert "turn-limited vehicle to the goal: shortest found (not proven) 1021.93" in r.stdout
    out = json.loads(cli("plan", "--scenario", str(f), "--vehicle", "turn-limited", "--json").stdout)
    assert out["own_exact_proven"] is False and out["own_exact_length"] == pytest.approx(out["length"])
    out = json.loads(cli("plan", "--vehicle", "turn-limited", "--json").stdout)
    assert out["own_exact_proven"] is True


def test_heatmap(tmp_path):
    png = tmp_path / "h.png"
    assert main(["heatmap", "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, words", [
    (["plan", "--start", "0", "0"], "scenario field 'start'"),
    (["plan", "--start", "nan", "0"], "finite"),
    (["plan", "--start", "1"], "--start"),
    (["plan", "--method", "magic"], "invalid choice"),
    (["plan", "--scenario", "missing.toml"], "cannot read"),
    (["plan", "--scenario", "BAD"], "unknown key"),
    (["plan", "--plot", "/proc/no/such/dir/p.png"], "nogo: error:"),
    (["heatmap"], "--out"),
    (["heatmap", "--out", "h.xyz"], "image type"),
    (["plan", "--plot", "DIR/"], "is a folder"),
    (["plan", "--plot", "p"], "image type"),
    (["plan", "--scenario", "/dev/zero"], "larger than"),
    (["map", "--method", "exact", "--extent", "nan", "--out", "OUT"], "extent"),
    (["map", "--method", "exact", "--extent", "inf", "--out", "OUT"], "extent"),
    (["map", "--method", "exact", "--spacing", "inf", "--out", "OUT"], "spacing"),
    (["map", "--method", "exact", "--extent", "1e6", "--spacing", "1", "--out", "OUT"], "larger than"),
    (["map", "--method", "pursuit", "--steps", "100000", "--out", "OUT"], "steps"),
    (["map", "--method", "exact", "--steps", "10", "--out", "OUT"], "--steps applies to"),
    (["reproduce", "--workers", "-1", "--out", "OUT"], "--workers"),
    (["plan", "--method", "pursuit", "--steps", "-3"], "steps must be"),
    (["plan", "--arc-step", "0"], "arc_step"),
    (["train", "--out", "/etc/passwd/x.zip"], "cannot write the agent"),
])
def test_bad_input_is_one_line_and_exit_code_2(args, words, tmp_path, cli):
    if "BAD" in args:
        bad = tmp_path / "bad.toml"
        bad.write_text("speeed = 3.0\n")
        args = [str(bad) if a == "BAD" else a for a in args]
    args = [str(tmp_path / "out") if a == "OUT" else str(tmp_path) + "/" if a == "DIR/" else a for a in args]
    if args[0] == "train":
        pytest.importorskip("stable_baselines3")  # without it the error is that it is missing
    r = cli(*args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], r.stderr


def test_plan_ps_json_carries_the_solver_details(capsys):
    pytest.importorskip("casadi")
    assert main(["plan", "--method", "ps", "--speed", "max", "--n-intervals", "5", "--n-nodes", "6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "ps" and out["success"]
    d = out["details"]
    assert d["speed"] == "max" and d["mesh"]["n_nodes"] == 6 and d["mesh"]["n_intervals"] >= 5
    assert d["iterations"] > 0 and d["status"].startswith("Solve") and d["penetration"] < 0
    assert abs(out["travel_time"] / (PAPER_LENGTH / 200) - 1) < 1e-3


def test_ps_flags_with_another_method_are_refused(cli):
    r = cli("plan", "--method", "exact", "--speed", "max")
    assert r.returncode == 2 and "--speed applies to --method ps |" in r.stderr and "only" in r.stderr


@pytest.mark.slow  # trains twice: about 5 s
def test_train_plan_and_plot_episode_with_a_tiny_agent(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "a.zip"
    assert main(["train", "--agent", "specialised", "--budget-steps", "400", "--seed", "1", "--no-progress",
                 "--until-steps-over-optimum", "2", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "agent saved to" in text and "stage 1: stopped on budget after 400 env steps" in text
    assert "stop rule: success >= 1, at most 2 steps over the fewest" in text
    assert main(["train", "--resume", str(out), "--budget-steps", "200", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "stage 2" in text and "stop rule: success >= 1, the step vehicle's fewest steps" in text
    assert main(["plan", "--method", "ddpg", "--agent", str(out), "--start", "-300", "-300", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["method"] == "ddpg" and got["points"][0] == [-300.0, -300.0] and "steps" in got["details"]
    png = tmp_path / "e.png"
    assert main(["plot-episode", "--agent", str(out), "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, words", [
    (["plan", "--method", "ddpg"], "needs one: --agent"),
    (["plan", "--method", "ddpg", "--agent", "missing.zip"], "not found"),
    (["plan", "--method", "exact", "--agent", "x.zip"], "--agent applies to --method ddpg"),
    (["plan", "--method", "exact", "--critic-search", "9"], "--critic-search applies to --method ddpg"),
    (["plan", "--method", "ddpg", "--agent", "x.zip", "--critic-search", "1"], "critic_search must be 0"),
    (["train", "--agent", "specialised"], "--out FILE.zip is required"),
    (["train", "--resume", "missing.zip"], "not found"),
])
def test_agent_commands_bad_input(args, words, cli):
    pytest.importorskip("stable_baselines3")  # without it the error is that it is missing (tested below)
    r = cli(*args)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and words in r.stderr, r.stderr


@pytest.mark.parametrize("args", [["train", "--agent", "specialised", "--out", "a.zip"],
                                  ["train", "--resume", "a.zip"], ["plan", "--method", "ddpg", "--agent", "a.zip"],
                                  ["plan", "--method", "ps"]])
def test_a_missing_optional_dependency_is_named_with_its_extra(args, cli, monkeypatch):
    import nogo.planners.base as base
    monkeypatch.setattr(base, "available", lambda module: module not in ("stable_baselines3", "casadi"))
    r = cli(*args)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "needs stable_baselines3: pip install 'nogo[rl]'" in r.stderr or \
        "needs casadi: pip install 'nogo[ps]'" in r.stderr, r.stderr


def test_python_dash_m_nogo_and_the_version():
    from nogo.version import __version__
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"nogo {__version__}"


def test_methods_and_every_config_field_reach_the_command_line(capsys):
    import dataclasses

    from nogo.planners import METHODS
    from nogo.planners.ps.config import PSConfig
    from nogo.rl.config import TrainConfig
    for command, configs in (("plan", [PSConfig] + [m.config_class() for m in METHODS.values()]),
                             ("train", [TrainConfig])):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = capsys.readouterr().out
        for cls in configs:
            for f in dataclasses.fields(cls):
                if f.name != "reward":  # a RewardConfig: set in Python
                    assert "--" + f.name.replace("_", "-") in text, (command, f.name)
    with pytest.raises(SystemExit):
        main(["map", "--help"])
    text = capsys.readouterr().out
    assert all(name in text for name in METHODS)


def test_an_internal_failure_is_one_line_and_exit_code_1(monkeypatch, capsys):
    import nogo.cli.plan as plan_cli

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(plan_cli, "plan", broken)
    assert main(["plan"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("nogo: failed: OSError") and "No space left" in err[0]


@pytest.mark.slow
def test_interrupted_training_exits_130_and_resumes_its_own_stage(tmp_path, monkeypatch, capsys):
    pytest.importorskip("stable_baselines3")
    from conftest import interrupt_training_at
    from nogo.rl.agent import read_info
    interrupt_training_at(monkeypatch, 240)
    out = tmp_path / "a.zip"
    assert main(["train", "--budget-steps", "480", "--learning-starts", "160", "--eval-every", "160",
                 "--no-progress", "--out", str(out)]) == 130
    assert "interrupted" in capsys.readouterr().out
    monkeypatch.undo()
    assert main(["train", "--resume", str(out), "--no-progress"]) == 0
    first, second = read_info(out).stages
    assert first.stopped == "interrupted" and second.config.noise_deg == first.config.noise_deg == 5.0
    assert second.config.budget_steps == 480 - first.env_steps  # what the stage had left
    for args, words in ((["--agent", "general"], "keeps its agent"), (["--scenario", "x.toml"], "--scenario")):
        r = run_cli("train", "--resume", str(out), *args)
        assert r.returncode == 2 and words in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.slow  # a vehicle map: about 3 s
def test_plan_and_map_with_the_vehicle_reference(tmp_path, capsys):
    assert main(["plan", "--method", "step-optimum", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and out["details"]["class"] == "feasible"
    assert out["details"]["steps"] == out["details"]["steps_lower_bound"] == 21 and len(out["points"]) == 22
    assert main(["plan", "--method", "step-optimum", "--start", "240", "100", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert not out["success"] and out["reason"] == "infeasible" and out["details"]["steps"] is None
    assert main(["map", "--method", "step-optimum", "--spacing", "100", "--out", str(tmp_path / "v")]) == 0
    assert "infeasible (proven)" in capsys.readouterr().out
    header = (tmp_path / "v" / "map.csv").read_text().splitlines()[0]
    assert header.endswith("steps,steps_lower_bound,class") and (tmp_path / "v" / "classes.png").is_file()


def test_a_gap_that_rounds_to_zero_prints_as_zero():
    from nogo.cli.common import percent
    assert percent(-3.5e-9, 3) == "0.000" and percent(-3.5e-9, 4, sign=True) == "+0.0000"
    assert percent(0.04634, 4, sign=True) == "+4.6340" and percent(-0.01, 2, sign=True) == "-1.00"
    assert percent(-0.0000051, 3) == "-0.001"


def test_the_old_method_name_vehicle_still_plans_with_a_note(capsys):
    assert main(["plan", "--method", "vehicle", "--steps", "21", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["method"] == "step-optimum"
    assert "--method vehicle is now --method step-optimum" in captured.err
    assert nogo.plan(nogo.Scenario(), "vehicle", steps=21).method == "step-optimum"


def test_a_map_made_under_the_old_method_name_resumes(tmp_path):
    from nogo.maps.runner import MapSpec, run_map
    out = tmp_path / "v"
    first = run_map(nogo.Scenario(), MapSpec("step-optimum", extent=500.0, spacing=250.0,
                                             options={"classes_only": True}), out)
    meta = json.loads((out / "map.json").read_text())
    (out / "map.json").write_text(json.dumps(json.loads(json.dumps(meta).replace('"step-optimum"', '"vehicle"'))))
    assert '"vehicle"' in (out / "map.json").read_text()
    again = run_map(nogo.Scenario(), MapSpec("vehicle", extent=500.0, spacing=250.0,
                                             options={"classes_only": True}), out)
    assert [r.class_ for r in again.rows] == [r.class_ for r in first.rows]


def test_a_map_made_before_an_option_was_added_resumes(tmp_path):
    """A PS map folder whose map.json lacks a config field added since (``oracle``) resumes as a map of that
    field's default; the same folder asked for another value is refused."""
    pytest.importorskip("casadi")
    from nogo.maps.runner import MapSpec, run_map
    out = tmp_path / "ps"
    spec = MapSpec("ps", extent=500.0, spacing=500.0)
    first = run_map(nogo.Scenario(), spec, out)
    meta = json.loads((out / "map.json").read_text())
    del meta["config"]["oracle"]
    (out / "map.json").write_text(json.dumps(meta))
    again = run_map(nogo.Scenario(), spec, out)
    assert [r.travel_time for r in again.rows] == [r.travel_time for r in first.rows]
    with pytest.raises(nogo.NogoError, match="other arguments"):
        run_map(nogo.Scenario(), MapSpec("ps", extent=500.0, spacing=500.0, options={"oracle": "none"}), out)
