"""``nogo reproduce``: the whole comparison on a scenario (the paper's by default), its figures, and the table.

The same pipeline runs on any scenario: agents trained for it (their stopping rules count steps against the
step vehicle's own optimum, so they hold on any layout), maps of every planner over a grid that fits its
bounds, the vehicle references, the report. The paper's own numbers appear only for the paper's scenario.

Writes into ``out``: the figures (``fig*.png``), ``maps/<name>/`` (tables and maps), ``agents/`` (reused when
present), ``results.json`` (every number), ``report.md`` and a self-contained ``report.html``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import statistics
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nogo.errors import NogoError
from nogo.maps.executor import Executor, LocalExecutor
from nogo.maps.feasibility import MapResult, MapSpec, grid_starts, run_map
from nogo.maps.headings import HeadingMaps, run_heading_maps, summarise
from nogo.planners import exact_length, make_planner, plan, plan_many
from nogo.planners.base import method
from nogo.plots import (
    plot_classes,
    plot_episode,
    plot_examples,
    plot_feasibility,
    plot_gap_map,
    plot_heading_panels,
    plot_heading_summary,
    plot_overlay,
    plot_ps_models,
    plot_reward_heatmap,
    save_figure,
)
from nogo.report.render import write_reports
from nogo.result import Plan, jsonable
from nogo.rl.agent import AgentInfo, load_agent, read_info
from nogo.rl.config import HEADINGS_SETTINGS, TrainConfig, new_agent_config
from nogo.rl.rollout import compiled_rollout
from nogo.scenario import AUTO_HEADING, Scenario
from nogo.shortest.oracle import exact_length_to_neighbourhood
from nogo.vehicles.step import sample_starts

HEADING_CRITIC = "_critic"
"""Suffix of the heading-general agent's maps folder with the critic search (``maps/ddpg_headings_critic``)."""
PAPER = {"ddpg_stage1_s": 5.75, "ddpg_stage2_s": 5.5, "ps_travel_s": 5.54, "ps_compute_s": 8.0,
         "exact_length": 1053.497, "exact_s": 5.2675}
"""The paper's own figures."""
EXAMPLE_STARTS = [(400.0, 400.0), (300.0, 480.0), (480.0, 200.0), (150.0, 450.0), (-100.0, 480.0),
                  (480.0, -150.0), (-450.0, 300.0), (100.0, -450.0)]
"""Starts of the example-path figures (the paper's Figs. 7-8)."""


@dataclass(frozen=True)
class Budgets:
    """Training budgets (environment steps) and the map grid of one reproduction."""

    stage1: int = 60_000
    """Environment steps of the specialised agent's first stage (5 degrees of noise); quick: 60,000."""
    stage2: int = 40_000
    """... of its second stage (1 degree); quick: 40,000."""
    general: int = 80_000
    """... of the general agent; quick: 80,000."""
    heading_general: int = 60_000
    """... of the heading-general agent (:data:`nogo.rl.config.HEADINGS_SETTINGS`); quick: 60,000."""
    spacing: float = 20.0
    """Spacing of the map grid (the paper's 20: 51 x 51 starts over [-500, 500]^2)."""
    headings: int = 16
    """Start headings 2 pi k / n of the heading-general agent's maps (trained with the general agent's
    budget), each against the step vehicle's feasible set at that heading."""
    critic_search: int = HEADINGS_SETTINGS["eval_critic_search"]
    """Turns of the critic search (:attr:`nogo.planners.rl.AgentConfig.critic_search`) the heading-general
    agent is mapped with as well as by its actor alone (the search its training evaluated with); 0: not."""

    @classmethod
    def quick(cls) -> Budgets:
        return cls()

    @classmethod
    def full(cls) -> Budgets:
        return cls(stage1=200_000, stage2=100_000, general=400_000, heading_general=400_000)


def reproduce(out: str | Path, budgets: Budgets, retrain: bool = False, executor: Executor | None = None,
              log: Callable[[str], None] = print, scenario: Scenario | None = None) -> dict[str, Any]:
    """Run everything on ``scenario`` (default: the paper's); returns (and writes) the results."""
    t0 = time.perf_counter()
    s = scenario or Scenario()
    check_comparable(s, budgets.spacing)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures: dict[str, str] = {}
    figures["fig2_heatmap"] = _save(save_figure(plot_reward_heatmap(s), out / "fig2_heatmap.png"), out)
    agents, training = _agents(s, out, budgets, retrain, log)
    figures.update(_episode_figures(s, agents, out))
    executor = executor or LocalExecutor()
    maps = _maps(s, agents, out, budgets, executor, log)
    figures.update(_map_figures(s, maps, out))
    headings = _heading_maps(s, agents, out, budgets, executor, log)
    searched = (_heading_maps(s, agents, out, budgets, executor, log, budgets.critic_search)
                if budgets.critic_search else None)
    figures.update(_heading_figures(s, headings, out))
    overlay, examples = _example_figures(s, agents, out)
    figures.update(examples)
    smart, smart_optimum = _smart_heading_plans(s, agents)
    table = comparison_table(s, {**overlay, **smart}, maps, training,
                             {label: smart_optimum for label in smart})
    speed = one_path_speed(s, agents["specialised"])
    results = {"one_path": speed, "smart_heading": smart_heading(maps),
               "heading_general": heading_general(headings, maps, searched, budgets.critic_search),
               "scenario": s.to_dict(), "is_paper": is_paper(s),
               "budgets": dataclasses.asdict(budgets),
               "paper": PAPER if is_paper(s) else None, "grid": grid_of(s, budgets.spacing),
               "turn_radius": s.turning_radius if turn_limited_possible(s) else None,
               "exact": {"length": exact_length(s), "travel_time": exact_length(s) / s.speed,
                         "length_to_neighbourhood": exact_length_to_neighbourhood(s),
                         "travel_time_to_neighbourhood": exact_length_to_neighbourhood(s) / s.speed},
               "table": table, "training": training, "figures": figures,
               "maps": {k: f"maps/{k}/map.csv" for k in maps}, "seconds": time.perf_counter() - t0}
    (out / "results.json").write_text(json.dumps(jsonable(results), indent=1))
    write_reports(out, results)
    log(f"reproduction written to {out}/ in {results['seconds']:.0f} s: report.md, report.html, results.json")
    return results


def smart_heading(maps: dict[str, MapResult]) -> dict[str, dict[str, int]]:
    """Grid starts reached with the smart initial heading, of all grid starts, per planner."""
    return {label: {"reached": sum(r.success for r in maps[MAP_OF[label + SMART]].rows),
                    "starts": len(maps[MAP_OF[label + SMART]].rows)} for label in ("DDPG general", "pursuit")}


def heading_general(headings: HeadingMaps, maps: dict[str, MapResult], searched: HeadingMaps | None = None,
                    critic_search: int = 0) -> dict[str, Any]:
    """The heading-general agent over the grid x headings against the step vehicle's feasible set there (all
    (start, heading) pairs, and per heading), and with the heading at the goal against the vehicle's map; the
    same with the critic search (``searched``, its maps; None: not run)."""
    def at_goal(name: str) -> dict[str, int]:  # each start headed at the goal, against the vehicle's map
        m = summarise(math.nan, maps[name], maps["vehicle"])
        return {"feasible": m.feasible, "reached": m.reached_feasible}

    out = {"headings": len(headings.headings), "pairs_feasible": headings.feasible,
           "pairs_reached": headings.reached_feasible, "share": headings.share,
           "unknown": sum(m.unknown for m in headings.summaries),
           "per_heading": [{"heading": m.heading, "feasible": m.feasible, "reached": m.reached_feasible}
                           for m in headings.summaries],
           "at_goal": at_goal("ddpg_headings_goal"), "critic_search": None}
    if searched is not None:
        out["critic_search"] = {"turns": critic_search, "pairs_reached": searched.reached_feasible,
                                "share": searched.share, "at_goal": at_goal("ddpg_headings_goal_critic")}
    return out


def median_seconds(fn: Callable[[], Any], repeats: int) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls, after one call that is not timed (builds, JITs)."""
    return interleaved_medians({"fn": (fn, repeats)}, 1)["fn"]


def interleaved_medians(calls: dict[str, tuple[Callable[[], Any], int]], rounds: int) -> dict[str, float]:
    """Median wall time of each ``fn()`` of ``calls`` (name: (fn, calls a round)), the calls of every name made
    in each of ``rounds`` rounds in turn, after one untimed call each (builds, JITs): so that all are measured
    over the same minutes of a machine whose speed drifts, and their ratios mean what they say."""
    for fn, _ in calls.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(rounds):
        for name, (fn, n) in calls.items():
            for _ in range(n):
                t0 = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - t0)
    return {name: statistics.median(t) for name, t in times.items()}


def one_path_speed(s: Scenario, agent, repeats: int = 15) -> dict[str, float]:
    """The paper's claim that a trained agent is hundreds of times faster than PS, checked for one path at a
    time (a vehicle plans one path, not a grid), each planner made once as a vehicle would (the agent loaded,
    PS's NLP built): median seconds of ``nogo.plan`` from the scenario's start for the agent and for PS, and
    of the agent's rollout alone (the judged path, no Plan or rewards), over ``repeats`` rounds of 10 agent
    plans, 10 rollouts and one PS plan (:func:`interleaved_medians`), and the ratios."""
    agent_planner, ps_planner = make_planner(agent.info.algo, agent=agent), make_planner("ps")
    start = np.array([s.start], dtype=float)
    m = interleaved_medians({
        "agent": (lambda: plan(s, planner=agent_planner), 10),
        "path": (lambda: compiled_rollout(agent_planner.policy, s, start, None, s.max_steps), 10),
        "ps": (lambda: plan(s, planner=ps_planner), 1)}, repeats)
    return {"agent_seconds": m["agent"], "path_seconds": m["path"], "ps_seconds": m["ps"],
            "ps_over_agent": m["ps"] / m["agent"], "ps_over_path": m["ps"] / m["path"]}


def is_paper(s: Scenario) -> bool:
    """Whether ``s`` is the paper's scenario (whatever its name)."""
    return dataclasses.replace(s, name="paper") == Scenario()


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


def _example_starts(s: Scenario) -> np.ndarray:
    """The paper's example starts (its Figs. 7-8) on its scenario; elsewhere eight random starts outside the
    zones and the goal's neighbourhood (seeded), the scenario's own start first."""
    if is_paper(s):
        return np.array(EXAMPLE_STARTS)
    return np.vstack([[s.start], sample_starts(s, np.random.default_rng(0), 7)])


def _own_vehicle(p: Plan, ref: Plan, rollout: bool, own_best: dict[str, float],
                 own_proven: dict[str, bool]) -> dict[str, Any]:
    """How a plan compares with the optimum of the vehicle it drives: a continuous path with the exact time
    of its own vehicle (``own_best``, by vehicle; ``own_proven``: whether that is proven the shortest), a
    rollout with the step vehicle's fewest steps."""
    if not rollout:
        vehicle = p.details.get("vehicle", "free")
        return {"own_vehicle": vehicle, "own_optimum_steps": None, "steps": None, "steps_gap": None,
                "optimal_proven": None, "own_exact_time": own_best[vehicle],
                "own_exact_proven": own_proven[vehicle],
                "own_gap": p.travel_time / own_best[vehicle] - 1 if p.success else None}
    optimum = ref.details["steps"] if ref.details["steps"] == ref.details["steps_lower_bound"] else None
    steps = p.details["steps"] if p.success else None
    return {"own_vehicle": "step", "own_optimum_steps": optimum, "steps": steps,
            "own_lower_bound": ref.details["steps_lower_bound"],
            "steps_gap": None if steps is None or optimum is None else steps - optimum,
            "optimal_proven": steps is not None and steps == ref.details["steps_lower_bound"]}


def _save(path: Path, out: Path) -> str:
    return str(path.relative_to(out))


# ---- agents ---------------------------------------------------------------------------------------------


def _trained(path: Path) -> bool:
    """Whether ``path`` holds an agent whose training ran to its end (not a Ctrl-C checkpoint, nor a file cut
    short while it was written)."""
    try:
        return path.is_file() and read_info(path).stages[-1].stopped != "interrupted"
    except NogoError:
        return False


def _train_side_by_side(jobs: list[tuple]) -> None:
    """Each job on a core of this machine (the agents are files here, whatever runs the maps); one core: in
    turn. A Ctrl-C (or an error) in one stops the rest: a job not started does not start, a running one saves
    its checkpoint before the interruption goes on."""
    if (os.cpu_count() or 1) < 2:
        for job in jobs:
            _train_agent(job)
        return
    with ProcessPoolExecutor(max_workers=2) as pool:  # leaving it waits for the running jobs
        futures = [pool.submit(_train_agent, job) for job in jobs]
        try:
            for fut in as_completed(futures):
                fut.result()
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


def _interrupted(agent) -> None:
    """Stop the reproduction where a training was interrupted (train and resume save a checkpoint, then return)."""
    if agent.info.stages[-1].stopped == "interrupted":
        raise KeyboardInterrupt


def _train_agent(job: tuple) -> None:
    """One agent of the reproduction, saved where ``paths`` say: the specialised agent's two stages (stage 1
    kept beside it for Fig. 3), the general agent, or the heading-general one (random start headings)."""
    import torch  # heavy: only when training

    from nogo.rl.train import resume, train  # imports Stable-Baselines3: only when training
    torch.set_num_threads(1)  # two trainings side by side, one core each
    kind, s, b, paths = job
    if kind in ("general", "general_headings"):
        _interrupted(train(s, agent_config(kind, s, b), paths[kind]))
        return
    paths["specialised"].unlink(missing_ok=True)  # stage 2 of an earlier run must not count as done
    _interrupted(train(s, agent_config("specialised", s, b), paths["specialised_stage1"]))
    for suffix in (".buffer.pkl", ".zip"):
        shutil.copy(paths["specialised_stage1"].with_suffix("").as_posix() + suffix,
                    paths["specialised"].with_suffix("").as_posix() + suffix)
    _interrupted(resume(paths["specialised"], budget_steps=b.stage2))


def agent_config(kind: str, s: Scenario, b: Budgets) -> TrainConfig:
    """The first training stage of the reproduction's agent ``kind`` (``specialised``, whose second stage
    :func:`nogo.rl.train.resume` derives from it; ``general``; ``general_headings``)."""
    if kind == "specialised":
        return new_agent_config("specialised", budget_steps=b.stage1)
    if kind == "general":
        return new_agent_config("general", s, budget_steps=b.general)
    return new_agent_config("general", s, budget_steps=b.heading_general, **HEADINGS_SETTINGS)


def _changed_settings(s: Scenario, b: Budgets, infos: dict[str, AgentInfo]) -> list[str]:
    """The agents (by file name, with their :func:`~nogo.rl.agent.read_info`) whose first stage was trained
    with other settings than the reproduction's now (a seed moved on by a restart aside), each with the fields
    that differ: e.g. agents of an older preset or of the other budget (``--quick`` / ``--full``)."""
    changed = []
    for name, info in infos.items():
        kind = "specialised" if name.startswith("specialised") else name
        wanted, had = agent_config(kind, s, b), info.stages[0].config
        fields = [f.name for f in dataclasses.fields(TrainConfig)
                  if f.name != "seed" and getattr(had, f.name) != getattr(wanted, f.name)]
        if fields:
            changed.append(f"{name} ({', '.join(fields)})")
    return changed


def _agents(s: Scenario, out: Path, b: Budgets, retrain: bool, log) -> tuple[dict, dict]:
    folder = out / "agents"
    paths = {k: folder / f"{k}.zip" for k in ("specialised_stage1", "specialised", "general", "general_headings")}
    changed = []
    trained = all(_trained(p) for p in paths.values())
    if trained and not retrain:
        infos = {k: read_info(p) for k, p in paths.items()}
        for info in infos.values():
            if info.scenario_.to_dict() != s.to_dict():
                raise NogoError(f"{folder}/ holds agents trained on scenario {info.scenario_.name!r}, not on "
                                f"{s.name!r}: use another --out, or --retrain to replace them (and the maps)")
        changed = _changed_settings(s, b, infos)
    if changed:
        log(f"the agents in {folder}/ were trained with other settings than this reproduction's: "
            f"{'; '.join(changed)}: training them again")
    if retrain or not trained or changed:
        shutil.rmtree(out / "maps", ignore_errors=True)  # maps of the old agents would be stale
        log("training the specialised agent (stage 1, then stage 2 with smaller noise), the general agent and "
            "the heading-general agent (random start headings), two at a time ...")
        _train_side_by_side([("specialised", s, b, paths), ("general", s, b, paths),
                             ("general_headings", s, b, paths)])
    else:
        log(f"reusing the agents in {folder}/ (--retrain to train them again)")
    agents = {k: load_agent(p, s) for k, p in paths.items()}
    training = {k: {"stages": [{"stopped": st.stopped, "env_steps": st.env_steps, "wall_seconds": st.wall_seconds,
                                "noise_deg": st.config.noise_deg} for st in a.info.stages],
                    "wall_seconds": sum(st.wall_seconds for st in a.info.stages),
                    "env_steps": a.info.env_steps, "observation": a.info.train_config.observation,
                    "action_search": a.info.train_config.action_search,
                    "net_arch": list(a.info.train_config.net_arch)} for k, a in agents.items()}
    return agents, training


def _episode_figures(s: Scenario, agents: dict, out: Path) -> dict[str, str]:
    figs = {}
    for key, name, stage in (("fig3_stage1", "specialised_stage1", "stage 1, 5 deg noise"),
                             ("fig4_stage2", "specialised", "stage 2, 1 deg noise")):
        p = plan(s, agents[name].info.algo, agent=agents[name])
        figs[key] = _save(save_figure(plot_episode(s, p, f"DDPG specialised agent, {stage}"),
                                      out / f"{key}.png"), out)
    return figs


# ---- maps -----------------------------------------------------------------------------------------------


def _maps(s: Scenario, agents: dict, out: Path, b: Budgets, executor: Executor, log) -> dict[str, MapResult]:
    g = grid_of(s, b.spacing)
    grid = {"extent": g["extent"], "spacing": g["spacing"], "center": g["center"]}
    turn = turn_limited_possible(s)
    specs = {
        "ddpg_specialised": MapSpec("ddpg", **grid, options={"agent": str(agents["specialised"].path)}),
        "ddpg_general": MapSpec("ddpg", **grid, options={"agent": str(agents["general"].path)}),
        "ps_fixed": MapSpec("ps", **grid, options={"speed": "fixed"}),
        "ddpg_ps": MapSpec("ddpg+ps", **grid, options={"agent": str(agents["general"].path)}),
        **({"ps_turn_limited": MapSpec("ps", **grid, options={"vehicle": "turn-limited"})} if turn else {}),
        "exact": MapSpec("exact", **grid),
        **({"exact_turn_limited": MapSpec("exact", **grid, options={"vehicle": "turn-limited"})} if turn else {}),
        "pursuit": MapSpec("pursuit", **grid),
        "vehicle": MapSpec("step-optimum", **grid, steps=2 * s.max_steps),
        # the smart initial heading (along the exact path's first leg), for the two step-vehicle planners
        "ddpg_general_auto": MapSpec("ddpg", **grid, heading=AUTO_HEADING,
                                     options={"agent": str(agents["general"].path)}),
        "pursuit_auto": MapSpec("pursuit", **grid, heading=AUTO_HEADING),
        "ddpg_headings_goal": MapSpec("ddpg", **grid, options=_heading_agent(agents)),
        **({"ddpg_headings_goal_critic": MapSpec("ddpg", **grid, options=_heading_agent(agents, b.critic_search))}
           if b.critic_search else {}),
    }
    maps = {}
    for name, spec in specs.items():
        log(f"map: {name} ...")
        maps[name] = run_map(s, spec, out / "maps" / name, executor)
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


def _heading_figures(s: Scenario, headings: HeadingMaps, out: Path) -> dict[str, str]:
    return {"headings_summary": _save(save_figure(plot_heading_summary(s, headings), out / "headings_summary.png"),
                                      out),
            "headings_panels": _save(save_figure(plot_heading_panels(s, headings), out / "headings_panels.png"),
                                     out)}


def _map_figures(s: Scenario, maps: dict[str, MapResult], out: Path) -> dict[str, str]:
    names = {"ddpg_specialised": "fig5_feasible_specialised", "ddpg_general": "fig6_feasible_general",
             "ps_fixed": "feasible_ps", "ddpg_ps": "feasible_ddpg_ps", "ps_turn_limited": "feasible_ps_turn_limited",
             "exact": "feasible_exact",
             "exact_turn_limited": "feasible_exact_turn_limited", "pursuit": "feasible_pursuit"}
    figs = {"vehicle_classes": _save(save_figure(plot_classes(s, maps["vehicle"]), out / "vehicle_classes.png"),
                                     out)}
    for name, key in names.items():
        if name not in maps:
            continue
        r = maps[name]
        label = f"{name}: feasible from {r.success_rate * 100:.1f} % of {len(r.rows)} starts"
        figs[key] = _save(save_figure(plot_feasibility(s, r, label), out / f"{key}.png"), out)
        if not name.startswith("exact"):  # its gap is 0 by definition
            figs[f"gap_{name}"] = _save(save_figure(plot_gap_map(s, r), out / f"gap_{name}.png"), out)
    return figs


# ---- example paths and the comparison --------------------------------------------------------------------


def turn_limited_possible(s: Scenario) -> bool:
    """Whether the turn-limited planners apply: every zone at least as wide as the turn radius."""
    return all(z.radius >= s.turning_radius for z in s.zones)


def _example_figures(s: Scenario, agents: dict, out: Path) -> tuple[dict[str, Plan], dict[str, str]]:
    starts = _example_starts(s)
    steps = 2 * s.max_steps
    figs = {}
    for key, name, label in (("fig7_examples_specialised", "specialised", "DDPG specialised agent"),
                             ("fig8_examples_general", "general", "DDPG general agent")):
        plans = plan_many(s, starts, agents[name].info.algo, agent=agents[name], steps=steps)
        figs[key] = _save(save_figure(plot_examples(s, plans, label), out / f"{key}.png"), out)
    overlay = {"DDPG specialised": plan(s, "ddpg", agent=agents["specialised"]),
               "DDPG general": plan(s, "ddpg", agent=agents["general"]),
               "DDPG heading-general": plan(s, "ddpg", agent=agents["general_headings"]),
               "PS fixed speed": plan(s, "ps", speed="fixed"), "PS max speed": plan(s, "ps", speed="max"),
               "DDPG general + PS": plan(s, "ddpg+ps", agent=agents["general"]), "exact": plan(s, "exact")}
    if turn_limited_possible(s):
        overlay["PS turn-limited"] = plan(s, "ps", vehicle="turn-limited")
        overlay["exact turn-limited"] = plan(s, "exact", vehicle="turn-limited")
    overlay["pursuit"] = plan(s, "pursuit")
    overlay["vehicle optimum"] = plan(s, "step-optimum")
    figs["overlay"] = _save(save_figure(plot_overlay(s, overlay, f"every planner from {s.start}"),
                                        out / "overlay.png"), out)
    figs["fig9_ps"] = _save(save_figure(plot_ps_models(s, overlay["PS fixed speed"], overlay["PS max speed"]),
                                        out / "fig9_ps.png"), out)
    return overlay, figs


SMART = " (smart heading)"
"""What the table adds to a step-vehicle planner's label for its row with ``start_heading = "auto"``."""


def _smart_heading_plans(s: Scenario, agents: dict) -> tuple[dict[str, Plan], Plan]:
    """The general agent and pursuit from the start with the smart initial heading (``start_heading =
    "auto"``), for rows of the table, and the step vehicle's own optimum from there with that heading, which
    those rows are compared with."""
    auto = dataclasses.replace(s, start_heading=AUTO_HEADING)
    plans = {"DDPG general" + SMART: plan(auto, "ddpg", agent=agents["general"]),
             "pursuit" + SMART: plan(auto, "pursuit")}
    return plans, plan(auto, "step-optimum")


MAP_OF = {"DDPG specialised": "ddpg_specialised", "DDPG general": "ddpg_general",
          "DDPG heading-general": "ddpg_headings_goal", "PS fixed speed": "ps_fixed",
          "DDPG general + PS": "ddpg_ps",
          "PS turn-limited": "ps_turn_limited", "exact": "exact", "exact turn-limited": "exact_turn_limited",
          "pursuit": "pursuit", "vehicle optimum": "vehicle",
          "DDPG general" + SMART: "ddpg_general_auto", "pursuit" + SMART: "pursuit_auto"}
TRAINING_OF = {"DDPG specialised": "specialised", "DDPG general": "general",
               "DDPG heading-general": "general_headings", "DDPG general" + SMART: "general"}
PAPER_OF = {"DDPG specialised": "DDPG 5.5 s (22 steps)", "PS fixed speed": "PS 5.54 s, about 8 s compute",
            "exact": "5.2675 s"}


def comparison_table(s: Scenario, plans: dict[str, Plan], maps: dict[str, MapResult],
                     training: dict, optima: dict[str, Plan] | None = None) -> list[dict[str, Any]]:
    """One row per method: travel time from the paper's start; the gap to the optimum of its own vehicle (the
    free or turn-limited vehicle's exact optimum for exact and PS; the step vehicle's proven fewest steps for
    rollouts) and to
    the free exact optimum (to the neighbourhood for rollouts); median compute time per path over the grid;
    training time; grid success share, and for rollouts the share of the step vehicle's feasible starts.

    A rollout is compared with ``plans["vehicle optimum"]`` (the step vehicle from the scenario's start
    heading), or with ``optima[label]`` where its row starts with another heading; such a row has no share of
    the vehicle's feasible starts, whose map is made at the scenario's heading."""
    best = exact_length(s) / s.speed
    best_nbhd = exact_length_to_neighbourhood(s) / s.speed
    optima = optima or {}
    own_best = {"free": best, "turn-limited": plans["exact turn-limited"].travel_time
                if "exact turn-limited" in plans else math.nan}
    # the turn-limited exact path is not proven where the bounds made it leave the plane's (nogo.shortest.dubins)
    own_proven = {"free": True, "turn-limited": bool(plans["exact turn-limited"].details.get("exact", True))
                  if "exact turn-limited" in plans else True}
    feasible = {(r.ix, r.iy) for r in maps["vehicle"].rows if r.class_ == "feasible"}
    rows = []
    for label, p in plans.items():
        rollout = method(p.method).stops_at_goal
        ref = best_nbhd if rollout else best
        m = maps.get(MAP_OF.get(label, ""))
        per_path = statistics.median(r.compute_seconds for r in m.rows) if m else p.compute_seconds
        own = _own_vehicle(p, optima.get(label, plans["vehicle optimum"]), rollout, own_best, own_proven)
        reached = {(r.ix, r.iy) for r in m.rows if r.success} if m else set()
        share = len(reached & feasible) / len(feasible) if rollout and m and label not in optima else None
        rows.append({
            **own, "vehicle_feasible_share": share,
            "method": label, "success": p.success, "travel_time": p.travel_time if p.success else None,
            "reference": "exact to the neighbourhood" if rollout else "exact to the goal",
            "exact_time": ref, "gap": (p.travel_time / ref - 1) if p.success else None,
            "gap_to_goal_optimum": (p.travel_time / best - 1) if p.success else None,
            "compute_seconds_per_path": per_path,
            "training_seconds": training[TRAINING_OF[label]]["wall_seconds"] if label in TRAINING_OF else 0.0,
            "grid_success": m.success_rate if m else None,
            "paper": PAPER_OF.get(label, "") if is_paper(s) else "",
        })
    return rows

