"""``nogo reproduce``: the whole comparison on a scenario (the paper's by default), its figures, and the table.

The same pipeline runs on any scenario: agents trained for it (their stopping rules count steps against the
step vehicle's own optimum, so they hold on any layout), maps of every experiment (:mod:`nogo.report.experiments`)
over a grid that fits its bounds, the step vehicle's optimum, the report. The paper's own numbers appear only
for the paper's scenario.

Writes into ``out``: the figures (``fig*.png``), ``maps/<name>/`` (tables and maps), ``agents/`` (reused when
present), ``results.json`` (every number), ``report.md`` and a self-contained ``report.html``."""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from nogo.errors import NogoError
from nogo.maps.executor import Executor, LocalExecutor
from nogo.maps.headings import HeadingMaps, run_heading_maps
from nogo.maps.runner import MapResult, MapSpec, grid_starts, run_map
from nogo.planners import plan
from nogo.plots import (
    plot_reward_heatmap,
    save_figure,
)
from nogo.reference import free_reference
from nogo.report.agents import Budgets, train_agents
from nogo.report.comparison import comparison_table, heading_general, oracle_free, smart_heading
from nogo.report.experiments import Experiment, experiments_for, is_paper, turn_limited_possible
from nogo.report.figures import _save, episode_figures, example_figures, heading_figures, map_figures, plans_from_start
from nogo.report.render import write_reports
from nogo.report.timing import one_path_speed
from nogo.result import jsonable
from nogo.rl.agent import load_agent
from nogo.scenario import Scenario

HEADING_CRITIC = "_critic"
"""Suffix of the heading-general agent's maps folder with the critic search (``maps/ddpg_headings_critic``)."""
PAPER = {"ddpg_stage1_s": 5.75, "ddpg_stage2_s": 5.5, "ps_travel_s": 5.54, "ps_compute_s": 8.0,
         "exact_length": 1053.497, "exact_s": 5.2675}
"""The paper's own figures."""


def reproduce(out: str | Path, budgets: Budgets, retrain: bool = False, executor: Executor | None = None,
              log: Callable[[str], None] = print, scenario: Scenario | None = None,
              any_layout: str | Path | None = None) -> dict[str, Any]:
    """Run every experiment (:mod:`nogo.report.experiments`) on ``scenario`` (default: the paper's); returns
    (and writes) the results. ``any_layout``: an any-layout agent's file, planned with as it is (its row
    "DDPG any-layout"; trained elsewhere, on no layout of this scenario)."""
    t0 = time.perf_counter()
    s = scenario or Scenario()
    check_comparable(s, budgets.spacing)
    given = given_agents(s, any_layout)
    experiments = experiments_for(s, budgets.critic_search, tuple(given))
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise NogoError(f"cannot make the output folder {str(out)!r}: {exc.strerror or exc}") from None
    figures: dict[str, str] = {}
    figures["fig2_heatmap"] = _save(save_figure(plot_reward_heatmap(s), out / "fig2_heatmap.png"), out)
    agents, training = train_agents(s, out, budgets, retrain, log)
    agents.update(given)
    training.update({k: {"wall_seconds": sum(st.wall_seconds for st in a.info.stages), "env_steps": a.info.env_steps,
                         "given": str(a.path)} for k, a in given.items()})
    figures.update(episode_figures(s, agents, out))
    executor = executor or LocalExecutor()
    maps = experiment_maps(s, experiments, agents, out, budgets, executor, log)
    figures.update(map_figures(s, experiments, maps, out))
    headings = _heading_maps(s, agents, out, budgets, executor, log)
    searched = (_heading_maps(s, agents, out, budgets, executor, log, budgets.critic_search)
                if budgets.critic_search else None)
    figures.update(heading_figures(s, headings, out))
    plans = plans_from_start(s, experiments, agents)
    figures.update(example_figures(s, experiments, plans, agents, out))
    table = comparison_table(s, experiments, plans, maps, training)
    speed = one_path_speed(s, agents["specialised"])
    exact = {"goal": free_reference(s, "exact")[0], "neighbourhood": free_reference(s, "pursuit")[0]}
    results = {"one_path": speed, "smart_heading": smart_heading(experiments, maps),
               "heading_general": heading_general(headings, maps, searched, budgets.critic_search),
               "oracle_free": oracle_free(experiments, maps, s, agents),
               "scenario": s.to_dict(), "is_paper": is_paper(s),
               "budgets": dataclasses.asdict(budgets),
               "paper": PAPER if is_paper(s) else None, "grid": grid_of(s, budgets.spacing),
               "turn_radius": s.turning_radius if turn_limited_possible(s) else None,
               "exact": {"length": exact["goal"].length, "travel_time": exact["goal"].time,
                         "length_to_neighbourhood": exact["neighbourhood"].length,
                         "travel_time_to_neighbourhood": exact["neighbourhood"].time},
               "experiments": [report_entry(e) for e in experiments],
               "table": table, "training": training, "figures": figures,
               "maps": {k: f"maps/{k}/map.csv" for k in maps}, "seconds": time.perf_counter() - t0}
    (out / "results.json").write_text(json.dumps(jsonable(results), indent=1))
    write_reports(out, results)
    log(f"reproduction written to {out}/ in {results['seconds']:.0f} s: report.md, report.html, results.json")
    return results


def given_agents(s: Scenario, any_layout: str | Path | None) -> dict:
    """The agents the reproduction is given (checked before anything is trained): an any-layout agent that
    plans on ``s``."""
    if any_layout is None:
        return {}
    agent = load_agent(any_layout, s)
    if agent.info.config.get("agent") != "any-layout":
        raise NogoError(f"--any-layout {str(any_layout)!r}: that agent is {agent.info.config.get('agent')}; "
                        "give one of nogo train --agent any-layout")
    return {"any_layout": agent}


def report_entry(e: Experiment) -> dict[str, Any]:
    """What the renderer reads of an experiment: its label and where its figures go."""
    return {"label": e.label, "figure": e.figure, "section": e.section,
            "gap_figure": f"gap_{e.map}" if e.figure and e.gap_figure else None}


def grid_of(s: Scenario, spacing: float) -> dict[str, Any]:
    """The map grid: the paper's [-500, 500]^2 for bounds of [-600, 600]^2, in general the square of 5/6 of the
    bounds' smaller half-width round their centre."""
    (x0, x1), (y0, y1) = s.bounds
    return {"center": ((x0 + x1) / 2, (y0 + y1) / 2), "extent": min(x1 - x0, y1 - y0) / 2 * 5 / 6,
            "spacing": spacing}


def check_comparable(s: Scenario, spacing: float) -> None:
    """Refuse, before anything is trained, a scenario with nothing to compare: a goal no path reaches from
    the start (walled in), a grid spacing the maps cannot use, or a grid wholly inside the zones."""
    g = grid_of(s, spacing)
    spec = MapSpec("exact", extent=g["extent"], spacing=spacing, center=g["center"])  # checks the spacing
    if len(grid_starts(s, spec.extent, spec.spacing, spec.center)[1]) == 0:
        raise NogoError(f"scenario {s.name!r}: every start of the map grid lies inside a zone: nothing to map")
    if plan(s, "exact").reason == "unreachable":
        raise NogoError(f"scenario {s.name!r}: the goal cannot be reached from the start {list(s.start)} (walled "
                        "in by the zones): there is nothing to compare")


# ---- maps -----------------------------------------------------------------------------------------------


def experiment_maps(s: Scenario, experiments: list[Experiment], agents: dict, out: Path, b: Budgets,
                    executor: Executor, log) -> dict[str, MapResult]:
    """Each experiment's map over the grid (``maps/<map>/``), its agent by file, with its heading rule."""
    g = grid_of(s, b.spacing)
    files = {name: str(a.path) for name, a in agents.items()}
    maps = {}
    for e in experiments:
        if e.map is None:
            continue
        log(f"map: {e.map} ...")
        spec = MapSpec(e.method, g["extent"], g["spacing"], heading=e.heading, center=g["center"],
                       options=e.planner_options(files))
        maps[e.map] = run_map(s, spec, out / "maps" / e.map, executor)
    return maps


def _heading_maps(s: Scenario, agents: dict, out: Path, b: Budgets, executor: Executor, log,
                  critic_search: int = 0) -> HeadingMaps:
    """The heading-general agent's maps at ``b.headings`` start headings (by its actor alone, or with the
    critic's choice among ``critic_search`` turns), beside the step vehicle's."""
    g = grid_of(s, b.spacing)
    spec = MapSpec("ddpg", g["extent"], g["spacing"], center=g["center"], options=_heading_agent(agents, critic_search))
    how = f" with a critic search of {critic_search} turns" if critic_search else ""
    log(f"maps: the heading-general agent{how} and the vehicle at {b.headings} start headings ...")
    folder = out / "maps" / ("ddpg_headings" + (HEADING_CRITIC if critic_search else ""))
    return run_heading_maps(s, spec, b.headings, folder, executor, reference_out=out / "maps" / "vehicle_headings")


def _heading_agent(agents: dict, critic_search: int = 0) -> dict[str, Any]:
    """The planner options of the heading-general agent: its file, and the critic search where asked."""
    return {"agent": str(agents["general_headings"].path)} | ({"critic_search": critic_search} if critic_search else {})
