"""Random scenario files and command lines fed to ``nogo plan`` in-process: never a traceback, bad input is
one line and exit code 2, and no path reported successful that this file's own segment check rejects."""

import contextlib
import dataclasses
import functools
import io
import itertools
import json
import math
import tempfile
from pathlib import Path
from unittest import mock

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from nogo.cli import main
from nogo.cli import plan as plan_cli
from nogo.errors import NogoError
from nogo.planners import METHODS
from nogo.rl.config import WHOLE_LIMITS, TrainConfig
from nogo.scenario import load_scenario

KEYS = ["name", "start", "goal", "speed", "dt", "goal_radius", "max_steps", "bounds", "max_turn", "start_heading",
        "zones", "spede", "Start"]
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**20, 10**20),
                    st.sampled_from([0, 1, -1, 240, 600, 1e-300, 1e300, 1e8, 1e-3, 50.0, 0.25, 200.0]))
values = st.recursive(st.one_of(numbers, st.text(max_size=6), st.booleans()),
                      lambda inner: st.lists(inner, max_size=3), max_leaves=6)
zone = st.fixed_dictionaries({"center": st.lists(numbers, min_size=2, max_size=2), "radius": numbers},
                             optional={"radiuss": numbers})
documents = st.dictionaries(st.sampled_from(KEYS), values, max_size=5).flatmap(
    lambda d: st.builds(lambda zs: {**d, **({"zones": zs} if zs is not None else {})},
                        st.one_of(st.none(), st.lists(zone, max_size=3))))
coordinate = st.floats(-650, 650)
plausible = st.fixed_dictionaries(
    {"zones": st.lists(st.fixed_dictionaries({"center": st.lists(coordinate, min_size=2, max_size=2),
                                              "radius": st.floats(1e-3, 400)}), min_size=1, max_size=4)},
    optional={"start": st.lists(coordinate, min_size=2, max_size=2),
              "goal": st.lists(coordinate, min_size=2, max_size=2),
              "goal_radius": st.floats(1e-3, 200), "max_turn": st.floats(0.01, 3.2), "speed": st.floats(1, 1000),
              "start_heading": st.floats(-10, 10), "max_steps": st.integers(1, 200)})
documents = st.one_of(documents, plausible, plausible, plausible)
flags = st.lists(st.one_of(
    # ps, vehicle: budgeted below
    st.tuples(st.just("--method"), st.sampled_from(["exact", "pursuit", "ddpg", "magic"])),
    st.tuples(st.just("--start"), st.text(max_size=5), st.text(max_size=5)),
    st.tuples(st.just("--start"), numbers.map(str), numbers.map(str)),
    st.tuples(st.just("--start"), coordinate.map(str), coordinate.map(str)),
    st.tuples(st.just("--steps"), st.sampled_from(["-3", "0", "5", "48", "1e9", "x"])),
    st.tuples(st.just("--arc-step"), numbers.map(str)),
    st.tuples(st.just("--speed"), st.sampled_from(["fixed", "max", "warp"])),
    st.tuples(st.just("--json")), st.tuples(st.just("--bogus"))), max_size=4)


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v) if abs(v) < 2**63 else repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


def toml(doc: dict) -> str:
    return "".join(f"{k} = {toml_value(v)}\n" for k, v in doc.items())


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def segment_distance(p, q, c) -> float:
    dx, dy, wx, wy = q[0] - p[0], q[1] - p[1], p[0] - c[0], p[1] - c[1]
    a = dx * dx + dy * dy
    t = 0.0 if a == 0 else min(1.0, max(0.0, -(dx * wx + dy * wy) / a))
    return math.hypot(wx + t * dx, wy + t * dy)


def first_touch(p, q, c, radius) -> float | None:
    """The first t in [0, 1] at which p + t (q - p) is within ``radius`` of c; None where never."""
    dx, dy, wx, wy = q[0] - p[0], q[1] - p[1], p[0] - c[0], p[1] - c[1]
    if math.hypot(wx, wy) <= radius:
        return 0.0
    a, b, cc = dx * dx + dy * dy, 2 * (dx * wx + dy * wy), wx * wx + wy * wy - radius * radius
    disc = b * b - 4 * a * cc
    if a == 0 or disc < 0:
        return None
    t = (-b - math.sqrt(disc)) / (2 * a)
    return t if 0 <= t <= 1 else None


def check_path(scenario, out: dict, rollout: bool) -> None:
    """Clear of every zone and inside the bounds up to where it reaches the neighbourhood (a rollout stops
    there: the first event decides), and it does reach it."""
    pts = out["points"]
    if rollout:
        for k, (p, q) in enumerate(itertools.pairwise(pts)):
            t = first_touch(p, q, scenario.goal, scenario.goal_radius)
            if t is not None:
                pts = [*pts[:k + 1], [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]]
                break
    (x0, x1), (y0, y1) = scenario.bounds
    slack = 1e-6 + 1e-12 * max(abs(v) for p in pts for v in p)
    for p, q in itertools.pairwise(pts):
        for z in scenario.zones:
            assert segment_distance(p, q, z.center) >= z.radius - slack, (p, q, z)
    for p in pts:
        assert x0 - slack <= p[0] <= x1 + slack and y0 - slack <= p[1] <= y1 + slack
    near = min(segment_distance(p, q, scenario.goal) for p, q in zip(pts, pts[1:] or [pts[0]], strict=False))
    assert near <= scenario.goal_radius + slack


VEHICLE_BUDGET = {"max_work": 20_000, "max_nodes": 20_000, "proof_nodes": 20_000, "tries": 1}
"""The step vehicle's reference within a small budget (a path and a bound all the same), so the test's time is
bounded: for ``--method step-optimum`` and for the reference the CLI plans beside a rollout."""


@pytest.mark.slow  # 400 examples: 20 s here
@settings(max_examples=400, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(documents, st.sampled_from(["exact", "pursuit", "ps", "step-optimum"]), flags)
def test_nogo_plan_never_lies_and_never_crashes(doc, method, flag_groups):
    vehicle = [f for k, v in VEHICLE_BUDGET.items() for f in (f"--{k.replace('_', '-')}", str(v))]
    budget = {"ps": ["--max-seconds", "1", "--max-iter", "300"], "step-optimum": vehicle}
    argv = ["plan", "--method", method, *budget.get(method, [])]
    for group in flag_groups:
        argv.extend(group)
    reference = functools.partial(plan_cli.own_reference, **VEHICLE_BUDGET)
    with tempfile.TemporaryDirectory() as tmp, mock.patch.object(plan_cli, "own_reference", reference):
        path = Path(tmp) / "s.toml"
        path.write_text(toml(doc), encoding="utf-8")
        code, out, err = run([*argv, "--scenario", str(path), "--json"])
        assert "Traceback" not in err
        assert code in (0, 2), (code, err)
        event(f"exit {code}")
        if code == 2:
            lines = err.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("nogo: error:"), err
            return
        result = json.loads(out.splitlines()[-1])
        event(f"{result['method']} {'success' if result['success'] else result['reason']}")
        if result["success"]:
            scenario = load_scenario(path)
            if "--start" in argv:
                i = len(argv) - 1 - argv[::-1].index("--start")
                scenario = scenario.with_start(float(argv[i + 1]), float(argv[i + 2]))
            check_path(scenario, result, rollout=METHODS[result["method"]].stops_at_goal)


TRAIN_FIELDS = sorted(f.name for f in dataclasses.fields(TrainConfig) if f.name != "reward")


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.dictionaries(st.sampled_from(TRAIN_FIELDS),
    st.one_of(st.integers(-2**70, 2**70), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
              st.booleans(), st.none(), st.lists(st.integers(-5, 5000), max_size=10).map(tuple)),
    max_size=4))
def test_a_training_config_of_any_values_is_valid_or_refused_naming_a_field(changes):
    """Every field of TrainConfig at random values, extremes and wrong types: a config whose numbers are in
    range, or a NogoError (never another exception), in bounded time (nothing is trained)."""
    try:
        cfg = TrainConfig(**changes)
    except NogoError as exc:
        assert str(exc)
        return
    for name, (low, high) in WHOLE_LIMITS.items():
        assert low <= getattr(cfg, name) <= high
    assert 0 < cfg.tau <= 1 and 0 < cfg.learning_rate <= 1 and all(1 <= w <= 4096 for w in cfg.net_arch)
