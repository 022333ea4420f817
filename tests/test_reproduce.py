import dataclasses
import json

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("casadi")

pytestmark = pytest.mark.slow  # the whole pipeline, small: about 10 s

import math  # noqa: E402

import nogo  # noqa: E402
from nogo.errors import NogoError  # noqa: E402
from nogo.maps.executor import LocalExecutor  # noqa: E402
from nogo.maps.runner import read_table  # noqa: E402
from nogo.report.agents import Budgets, _changed_settings, agent_config  # noqa: E402
from nogo.report.reproduce import reproduce  # noqa: E402
from nogo.rl.agent import read_info  # noqa: E402
from nogo.scenario import Scenario, Zone, builtin_scenario  # noqa: E402

TINY = Budgets(stage1=300, stage2=200, general=300, heading_general=300, spacing=200.0, headings=4)


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    results = reproduce(out, TINY,
                        executor=LocalExecutor(2), log=lambda *_: None)
    return out, results


def test_a_reproduction_given_no_any_layout_agent_has_no_row_for_one(reproduction):
    _, results = reproduction
    assert "DDPG any-layout" not in {r["method"] for r in results["table"]}


def test_every_file_the_report_names_exists(reproduction):
    out, results = reproduction
    for name in ("report.md", "report.html", "results.json"):
        assert (out / name).stat().st_size > 0
    md = (out / "report.md").read_text()
    for key, path in results["figures"].items():
        assert (out / path).read_bytes()[:4] == b"\x89PNG", key
        assert f"]({path})" in md
    for key in ("fig2_heatmap", "fig3_stage1", "fig4_stage2", "fig5_feasible_specialised",
                "fig6_feasible_general", "fig7_examples_specialised", "fig8_examples_general", "fig9_ps",
                "feasible_ps", "feasible_exact", "overlay", "vehicle_classes", "feasible_ps_turn_limited",
                "feasible_exact_turn_limited", "gap_ps_turn_limited"):
        assert key in results["figures"]
    assert "data:image/png;base64," in (out / "report.html").read_text()


def test_results_json_numbers_match_the_tables(reproduction):
    out, results = reproduction
    saved = json.loads((out / "results.json").read_text())
    assert saved["table"] == json.loads(json.dumps(results["table"]))
    by_method = {r["method"]: r for r in saved["table"]}
    for label, name in (("DDPG specialised", "ddpg_specialised"), ("DDPG general", "ddpg_general"),
                        ("PS fixed speed", "ps_fixed"), ("exact", "exact"), ("pursuit", "pursuit"),
                        ("PS turn-limited", "ps_turn_limited"), ("exact turn-limited", "exact_turn_limited"),
                        ("DDPG general + PS", "ddpg_ps"), ("PS fixed speed (no oracle)", "ps_fixed_no_oracle"),
                        ("DDPG general + PS (no oracle)", "ddpg_ps_no_oracle")):
        rows = read_table(out / saved["maps"][name])
        share = sum(r.success for r in rows) / len(rows)
        assert by_method[label]["grid_success"] == pytest.approx(share)
    exact = by_method["exact"]
    assert exact["travel_time"] == pytest.approx(5.267487, abs=1e-6) and exact["gap"] == pytest.approx(0.0)
    assert by_method["PS fixed speed"]["gap"] < 1e-3 and by_method["PS fixed speed (no oracle)"]["gap"] < 1e-3
    assert by_method["PS fixed speed (no oracle)"]["paper"] and not by_method["PS fixed speed"]["paper"]
    assert saved["exact"]["travel_time_to_neighbourhood"] == pytest.approx(1003.4974855 / 200)
    vehicle = by_method["vehicle optimum"]
    assert vehicle["steps"] == vehicle["own_optimum_steps"] == 21 and vehicle["optimal_proven"]
    for label in ("DDPG specialised", "DDPG general", "pursuit"):
        row = by_method[label]
        assert row["own_vehicle"] == "step" and 0 <= row["vehicle_feasible_share"] <= 1
        if row["steps"] is not None:
            assert row["steps"] >= 21 and row["optimal_proven"] == (row["steps"] == 21)
    assert by_method["PS fixed speed"]["own_vehicle"] == "free"
    combined = by_method["DDPG general + PS"]
    # against the free exact optimum, whichever side of the zone the tiny agent's rollout took
    assert combined["own_vehicle"] == "free" and combined["success"] and 0 <= combined["own_gap"] < 1e-3
    assert combined["own_gap"] == pytest.approx(combined["travel_time"] / exact["travel_time"] - 1, abs=1e-9)
    turn = by_method["PS turn-limited"]
    assert turn["own_vehicle"] == "turn-limited" and 0 <= turn["own_gap"] < 5e-4
    assert by_method["exact turn-limited"]["travel_time"] == pytest.approx(1053.9325562849 / 200, abs=1e-9)
    assert by_method["exact turn-limited"]["own_gap"] == pytest.approx(0.0)
    md = (out / "report.md").read_text()
    assert "Why these figures differ" in md and "optimal (proven): 21 steps" in md
    assert "PS / agent = " in md and saved["one_path"]["ps_over_agent"] > 0
    # the smart heading: its maps counted as saved, and pursuit reaches every grid start with it
    for label, name in (("DDPG general", "ddpg_general_auto"), ("pursuit", "pursuit_auto")):
        rows = read_table(out / saved["maps"][name])
        assert saved["smart_heading"][label] == {"reached": sum(r.success for r in rows), "starts": len(rows)}
    assert saved["smart_heading"]["pursuit"]["reached"] == saved["smart_heading"]["pursuit"]["starts"]
    assert "Smart initial heading" in md and "pursuit " in md
    # ... and its rows: the same maps' shares, compared with the step vehicle headed as they are
    auto = nogo.plan(dataclasses.replace(nogo.Scenario(), start_heading="auto"), "step-optimum")
    for label, name in (("DDPG general (smart heading)", "ddpg_general_auto"), ("pursuit (smart heading)",
                                                                                  "pursuit_auto")):
        row, rows = by_method[label], read_table(out / saved["maps"][name])
        assert row["grid_success"] == pytest.approx(saved["smart_heading"][label.split(" (")[0]]["reached"]
                                                    / len(rows))
        assert row["own_vehicle"] == "step" and row["vehicle_feasible_share"] is None
        assert row["own_lower_bound"] == auto.details["steps_lower_bound"]
        assert f"| {label} |" in md
    assert by_method["pursuit (smart heading)"]["grid_success"] == 1.0
    assert by_method["DDPG general (smart heading)"]["training_seconds"] == by_method["DDPG general"][
        "training_seconds"]
    # the heading-general agent: its pairs counted from the saved maps of each heading against the vehicle's
    hg = saved["heading_general"]
    assert hg["headings"] == 4 and len(hg["per_heading"]) == 4
    pairs = 0
    for k, (feasible, reached) in enumerate(heading_pairs(out, "ddpg_headings", 4)):
        assert hg["per_heading"][k]["feasible"] == len(feasible) and hg["per_heading"][k]["reached"] == len(reached)
        pairs += len(reached)
    assert hg["pairs_reached"] == pairs and hg["share"] == pytest.approx(pairs / hg["pairs_feasible"])
    assert by_method["DDPG heading-general"]["own_vehicle"] == "step"
    assert hg["at_goal"]["reached"] / hg["at_goal"]["feasible"] == pytest.approx(
        by_method["DDPG heading-general"]["vehicle_feasible_share"])
    assert by_method["DDPG heading-general"]["training_seconds"] > 0
    # and with the critic's choice among 9 turns: counted from its own maps, the goal heading's too
    cs = hg["critic_search"]
    assert cs["turns"] == 9
    pairs = sum(len(reached) for _, reached in heading_pairs(out, "ddpg_headings_critic", 4))
    assert cs["pairs_reached"] == pairs and cs["share"] == pytest.approx(pairs / hg["pairs_feasible"])
    goal = read_table(out / saved["maps"]["ddpg_headings_goal_critic"])
    vehicle = {(r.ix, r.iy) for r in read_table(out / saved["maps"]["vehicle"]) if r.class_ == "feasible"}
    assert cs["at_goal"] == {"feasible": len(vehicle), "reached": len({(r.ix, r.iy) for r in goal if r.success}
                                                                        & vehicle)}
    assert "critic's choice among the actor's turn and 9" in md
    assert "Heading-general agent" in md and "headings_summary" in results["figures"]


def heading_pairs(out, folder: str, n: int):
    """Per heading of the saved maps: the vehicle's feasible grid cells, and those of them the agent reached."""
    for k in range(n):
        agent = read_table(out / "maps" / folder / f"heading_{k:02d}" / "map.csv")
        vehicle = read_table(out / "maps" / "vehicle_headings" / f"heading_{k:02d}" / "map.csv")
        feasible = {(r.ix, r.iy) for r in vehicle if r.class_ == "feasible"}
        yield feasible, {(r.ix, r.iy) for r in agent if r.success} & feasible


def test_agents_are_reused(reproduction):
    out, _ = reproduction
    messages = []
    reproduce(out, TINY, log=messages.append)
    assert any("reusing the agents" in m for m in messages)


def test_agents_trained_with_other_settings_are_named_and_not_reused(reproduction):
    """An agent file of another preset or budget (an older nogo, or --quick against --full) is not reused."""
    out, _ = reproduction
    s = Scenario()
    paths = {k: out / "agents" / f"{k}.zip" for k in ("specialised_stage1", "specialised", "general",
                                                       "general_headings")}
    infos = {k: read_info(p) for k, p in paths.items()}
    assert _changed_settings(s, TINY, infos) == []
    assert agent_config("general_headings", s, TINY).policy_delay == 2
    more = dataclasses.replace(TINY, heading_general=400)
    assert _changed_settings(s, more, infos) == ["general_headings (budget_steps)"]
    assert _changed_settings(s, dataclasses.replace(TINY, stage1=301), infos) == [
        "specialised_stage1 (budget_steps)", "specialised (budget_steps)"]


def test_reproduce_on_another_scenario_has_no_paper_parts(tmp_path):
    from nogo.rl.config import new_agent_config
    from nogo.rl.train import train
    s = builtin_scenario("separate")
    any_layout = train(Scenario(), new_agent_config("any-layout", budget_steps=200, learning_starts=100, n_envs=2,
                                                    n_eval_starts=2, eval_every=100, net_arch=(16, 16),
                                                    action_search=0), tmp_path / "given" / "any.zip")
    results = reproduce(tmp_path, TINY, executor=LocalExecutor(2), log=lambda *_: None, scenario=s,
                        any_layout=any_layout.path)
    rows = {r["method"]: r for r in results["table"]}
    assert "DDPG any-layout" in rows and rows["DDPG any-layout"]["training_seconds"] > 0
    assert (tmp_path / "maps" / "ddpg_any_layout" / "map.csv").is_file()
    with pytest.raises(NogoError, match="give one of nogo train --agent any-layout"):
        reproduce(tmp_path, TINY, log=lambda *_: None, scenario=s, any_layout=tmp_path / "agents" / "general.zip")
    assert not results["is_paper"] and results["paper"] is None
    assert results["scenario"]["name"] == "separate" and results["exact"]["length"] == pytest.approx(
        nogo.plan(s, "exact").length)
    md = (tmp_path / "report.md").read_text()
    assert "(separate)" in md and "5.2675" not in md and "| paper |" not in md
    assert "travel time from (500, 450)" in md
    assert all(r["paper"] == "" for r in results["table"])
    rows = read_table(tmp_path / results["maps"]["exact"])
    assert rows and all(r.success == (r.reason == "reached") for r in rows)
    with pytest.raises(NogoError, match="trained on scenario 'separate'"):
        reproduce(tmp_path, TINY, log=lambda *_: None)


def test_reproduce_refuses_what_cannot_be_compared_before_training(tmp_path):
    ring = tuple(Zone((-200 + 100 * math.cos(k * math.pi / 4), -400 + 100 * math.sin(k * math.pi / 4)), 60.0)
                 for k in range(8))
    walled = Scenario(name="walled", zones=ring)
    with pytest.raises(NogoError, match="cannot be reached"):
        reproduce(tmp_path / "w", Budgets(spacing=200.0), log=lambda *_: None, scenario=walled)
    with pytest.raises(NogoError, match="spacing"):
        reproduce(tmp_path / "s", Budgets(spacing=5000.0), log=lambda *_: None)
    assert not (tmp_path / "w" / "agents").exists()


def test_an_interrupted_training_stops_the_reproduction_and_is_not_reused(tmp_path, monkeypatch):
    """Ctrl-C in either of the two trainings (side by side in two processes) stops the pipeline; the
    checkpoints it leaves are not taken for trained agents by the next run."""
    from conftest import interrupt_training_at
    from nogo.report.agents import _trained
    interrupt_training_at(monkeypatch, 150)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path, TINY, executor=LocalExecutor(2),
                  log=lambda *_: None)
    saved = sorted((tmp_path / "agents").glob("*.zip"))
    assert saved and not any(_trained(p) for p in saved)
    from nogo.rl.agent import read_info
    assert all(read_info(p).stages[-1].stopped == "interrupted" for p in saved)  # whole files: both saved
    assert not (tmp_path / "maps").exists() and not (tmp_path / "results.json").exists()


def test_interleaved_medians_call_each_in_turn_every_round():
    from nogo.report.timing import interleaved_medians

    order = []
    calls = {"a": (lambda: order.append("a"), 2), "b": (lambda: order.append("b"), 1)}
    medians = interleaved_medians(calls, 3)
    assert order == ["a", "b"] + ["a", "a", "b"] * 3  # one untimed call each, then the rounds
    assert set(medians) == {"a", "b"} and all(m >= 0 for m in medians.values())


def test_the_table_names_an_own_optimum_that_is_not_proven():
    """A turn-limited exact path the bounds made leave the plane's (not proven the shortest) is named so in the
    report's column, not "exact"."""
    from nogo.report.render import _own
    row = {"own_vehicle": "turn-limited", "own_gap": 8e-5, "own_exact_proven": False}
    assert _own(row) == "+0.008 % (turn-limited vehicle, shortest found, not proven)"
    assert _own({**row, "own_exact_proven": True}) == "+0.008 % (turn-limited vehicle, exact)"


def test_the_report_says_what_the_exact_planners_help_is_worth(reproduction):
    out, results = reproduction
    free = results["oracle_free"]
    assert set(free) == {"PS fixed speed", "DDPG general + PS"}
    for v in free.values():
        assert v["none"]["starts"] == v["oracle"]["starts"] > 0 and 0 <= v["none"]["worse"] <= v["none"]["solved"]
    assert "Without the exact planner's help, over the grid: PS fixed speed:" in (out / "report.md").read_text()
    side = free["DDPG general + PS"]["other_side"]  # by winding round the zones' centres
    assert 0 <= side["solved"] <= side["starts"] <= free["DDPG general + PS"]["none"]["starts"]
    assert 0.0 <= side["share"] <= 1.0 and "passes a zone on the other side" in (out / "report.md").read_text()
