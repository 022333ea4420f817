"""Every option of every command at random values, extremes and wrong types: exit 0, or one line and exit 2, and
never a traceback. The options are read from the parser itself, so a new one is fuzzed without a word here;
the work each command would then do (plan, map, train, evaluate, simulate, reproduce) is replaced by the check
that it was handed validated settings, so the test's time stays bounded."""

from __future__ import annotations

import argparse
import contextlib
import io
import time
from unittest import mock

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

pytest.importorskip("stable_baselines3")

from nogo.cli import build_parser, main
from nogo.report.reproduce import check_comparable as real_check_comparable


class Accepted(BaseException):
    """Raised where a command's real work would begin: every setting it was given passed validation."""


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


COMMANDS = _subparsers()

ints = st.one_of(st.integers(-2**70, 2**70), st.sampled_from([0, 1, -1, 2, 3, 100, 1000, 10**6, 2**31, 2**63]))
floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, -0.0, 1e-300, 1e300, 0.5, 20.0, 50.0, 200.0, 1e9]))
junk = st.sampled_from(["", "x", "nan", "inf", "-inf", "1e9", "0x10", "--", "1,2", "None"])


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from nogo.rl.config import TrainConfig
    from nogo.rl.train import train
    from nogo.scenario import Scenario
    root = tmp_path_factory.mktemp("options")
    (root / "cwd").mkdir()
    agent = train(Scenario(), TrainConfig(budget_steps=160, learning_starts=80, eval_every=160, buffer_size=500,
                                          batch_size=16), root / "agent.zip")
    (root / "s.toml").write_text("start = [300.0, 300.0]\n")
    (root / "bad.toml").write_text("speed = -1\n")
    return {"agent": str(agent.path), "scenario": str(root / "s.toml"), "bad": str(root / "bad.toml"),
            "dir": str(root / "out"), "png": str(root / "f.png"), "txt": str(root / "f.txt"),
            "missing": str(root / "nope" / "x.zip"), "cwd": str(root / "cwd")}


def _values(action: argparse.Action, files: dict) -> st.SearchStrategy:
    """Strings for one option, by what the parser expects of it (plus what it does not)."""
    if action.nargs == 0:
        return st.just([])
    default = action.default if isinstance(action.default, int | float) and not isinstance(action.default, bool) \
        else None
    kind = getattr(action.type, "__name__", "")
    if action.choices:
        one = st.one_of(st.sampled_from(sorted(map(str, action.choices))), junk)
    elif kind in ("int", "whole number"):
        near = st.sampled_from([1, 2, 8]) if default is None else st.sampled_from([default, 2 * default, default // 2])
        one = st.one_of(near.map(str), near.map(str), near.map(str), ints.map(str), junk)
    elif kind == "float":
        near = st.sampled_from([0.5, 1.0, 50.0] if default is None else [default, 2 * default, default / 2])
        one = st.one_of(near.map(repr), near.map(repr), near.map(repr), floats.map(repr), junk)
    elif kind == "heading_arg":
        one = st.one_of(floats.map(repr), st.sampled_from(["auto", "goal"]), junk)
    elif action.dest in ("agent", "resume", "file"):  # mostly the real agent
        one = st.one_of(st.just(files["agent"]), st.just(files["agent"]), st.sampled_from(list(files.values())), junk)
    else:  # a path or a name
        one = st.one_of(st.sampled_from([*list(files.values()), "paper", "three_zones", "nope"]), junk)
    if action.nargs == 2:
        return st.lists(one, min_size=2, max_size=2)
    if action.nargs in ("+", "*"):
        return st.lists(one, min_size=1, max_size=3)
    return one.map(lambda v: [v])


def _method_flags() -> dict[str, set[str]]:
    """Each method's own options, by their dest names (the flags of its config's fields)."""
    import dataclasses

    from nogo.planners import METHODS
    return {name: {f.name for f in dataclasses.fields(m.config_class())} for name, m in METHODS.items()}


METHOD_FLAGS = _method_flags()
AGENT_METHODS = {m for m, flags in METHOD_FLAGS.items() if "agent" in flags}
OWN = set().union(*METHOD_FLAGS.values())


def _command_lines(files):
    def for_command(name):
        if "method" in {a.dest for a in COMMANDS[name]._actions}:  # one method, its own options and the rest
            return st.sampled_from(sorted(METHOD_FLAGS)).flatmap(lambda m: lines(name, m))
        return lines(name, None)

    def lines(name, method):
        options = [a for a in COMMANDS[name]._actions if a.option_strings and a.dest not in ("help", "method")
                   and (method is None or a.dest not in OWN or a.dest in METHOD_FLAGS[method])]
        positional = [a for a in COMMANDS[name]._actions if not a.option_strings and a.dest != "help"]
        required = [a for a in options if a.required or (a.dest == "agent" and method in AGENT_METHODS)]
        optional = [a for a in options if not a.required]
        pick = st.lists(st.sampled_from(optional), max_size=4, unique_by=lambda a: a.dest) if optional \
            else st.just([])

        def build(chosen):
            chosen = required + chosen
            parts = [st.just([a.option_strings[-1]]).flatmap(lambda flag, a=a: _values(a, files).map(
                lambda v, flag=flag: flag + v)) for a in chosen]
            parts += [_values(a, files) for a in positional]
            head = [name] + (["--method", method] if method else [])
            return st.tuples(*parts).map(lambda groups: head + [x for g in groups for x in g]) if parts \
                else st.just(head)
        return pick.flatmap(build)
    return st.sampled_from(sorted(COMMANDS)).flatmap(for_command)


def _accept(*args, **kwargs):
    raise Accepted


def _plan_checked(scenario, method="exact", **options):
    from nogo.planners import make_planner
    make_planner(method, **options)  # the options build the planner's validated config
    raise Accepted


def _map_checked(scenario, spec, *args, **kwargs):
    from nogo.maps.runner import grid_starts, planner_options
    from nogo.planners import make_planner
    make_planner(spec.method, **planner_options(scenario, spec))
    grid_starts(scenario, spec.extent, spec.spacing, spec.center)  # the grid the spec allows is bounded
    raise Accepted


def _comparable_checked(s, spacing):
    real_check_comparable(s, spacing)
    raise Accepted


def _fly_checked(scenario, method, options=None, config=None, reference=False):
    from nogo.simulation.deciders import Decider
    Decider(method, options, scenario)  # the options build the planner in closed loop, or are refused
    raise Accepted


def _fly_many_checked(scenarios, method, options=None, config=None, *args, **kwargs):
    from nogo.scenario import builtin_scenario
    _fly_checked(scenarios[0] if scenarios else builtin_scenario("patrol"), method, options)


def _moving_checked(out, size, seed, any_layout):
    from pathlib import Path

    from nogo.report.moving import moving_folder
    moving_folder(Path(out))
    raise Accepted


def _resume_checked(path, out, progress, trust, changes):
    from nogo.rl.agent import read_info
    from nogo.rl.config import next_stage_config
    next_stage_config(read_info(path).stages, **changes)
    raise Accepted


def _run(argv, cwd):
    out, err = io.StringIO(), io.StringIO()
    patches = [mock.patch("nogo.cli.plan.plan", _plan_checked), mock.patch("nogo.cli.train.plan", _plan_checked),
               mock.patch("nogo.cli.map.run_map", _map_checked), mock.patch("nogo.cli.map.run_heading_maps", _accept),
               mock.patch("nogo.cli.map.make_executor", lambda *a, **k: contextlib.nullcontext()),
               mock.patch("nogo.rl.train._train", _accept), mock.patch("nogo.rl.train._resume", _resume_checked),
               mock.patch("nogo.report.reproduce.check_comparable", _comparable_checked),
               mock.patch("nogo.cli.evaluate.make_executor", lambda *a, **k: contextlib.nullcontext()),
               mock.patch("nogo.cli.evaluate.evaluate_agent", _accept),
               mock.patch("nogo.cli.simulate.fly", _fly_checked), mock.patch("nogo.cli.simulate.fly_many",
                                                                         _fly_many_checked),
               mock.patch("nogo.cli.simulate.make_executor", lambda *a, **k: contextlib.nullcontext()),
               mock.patch("nogo.report.moving.reproduce_moving", _moving_checked),
               mock.patch("nogo.plots.plot_reward_heatmap", _accept)]
    with contextlib.ExitStack() as stack, contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            contextlib.chdir(cwd):  # a relative --out lands there
        for p in patches:
            stack.enter_context(p)
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code
        except Accepted:
            code = "accepted"
    return code, out.getvalue(), err.getvalue()


@pytest.mark.slow  # 600 command lines: about 15 s here
@settings(max_examples=600, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_every_option_of_every_command_is_validated_where_it_is_parsed(files, data):
    argv = data.draw(_command_lines(files))
    t0 = time.perf_counter()
    code, out, err = _run(argv, files["cwd"])
    assert time.perf_counter() - t0 < 30, argv  # no value makes a command hang before its work
    assert "Traceback" not in err + out, (argv, err)
    assert code in (0, 2, "accepted"), (argv, code, err)
    event(f"{argv[0]}: {code} {err.strip()[:60]}")
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("nogo: error:"), (argv, err)
