"""The reproduction's figures: the training episodes, each experiment's map figures, the heading maps, the example
paths and the overlay of every planner from the start."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from nogo.maps.headings import HeadingMaps
from nogo.maps.runner import MapResult
from nogo.planners import plan, plan_many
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
    save_figure,
)
from nogo.report.experiments import PS_FIXED, PS_MAX, Experiment, is_paper
from nogo.result import Plan
from nogo.scenario import Scenario
from nogo.vehicles.step import sample_starts

EXAMPLE_STARTS = [(400.0, 400.0), (300.0, 480.0), (480.0, 200.0), (150.0, 450.0), (-100.0, 480.0),
                  (480.0, -150.0), (-450.0, 300.0), (100.0, -450.0)]
"""Starts of the example-path figures (the paper's Figs. 7-8)."""


def _example_starts(s: Scenario) -> np.ndarray:
    """The paper's example starts (its Figs. 7-8) on its scenario; elsewhere eight random starts outside the
    zones and the goal's neighbourhood (seeded), the scenario's own start first."""
    if is_paper(s):
        return np.array(EXAMPLE_STARTS)
    return np.vstack([[s.start], sample_starts(s, np.random.default_rng(0), 7)])


def _save(path: Path, out: Path) -> str:
    return str(path.relative_to(out))


def episode_figures(s: Scenario, agents: dict, out: Path) -> dict[str, str]:
    figs = {}
    for key, name, stage in (("fig3_stage1", "specialised_stage1", "stage 1, 5 deg noise"),
                             ("fig4_stage2", "specialised", "stage 2, 1 deg noise")):
        p = plan(s, agents[name].info.algo, agent=agents[name])
        figs[key] = _save(save_figure(plot_episode(s, p, f"DDPG specialised agent, {stage}"),
                                      out / f"{key}.png"), out)
    return figs


def heading_figures(s: Scenario, headings: HeadingMaps, out: Path) -> dict[str, str]:
    return {"headings_summary": _save(save_figure(plot_heading_summary(s, headings), out / "headings_summary.png"),
                                      out),
            "headings_panels": _save(save_figure(plot_heading_panels(s, headings), out / "headings_panels.png"),
                                     out)}


def map_figures(s: Scenario, experiments: list[Experiment], maps: dict[str, MapResult],
                out: Path) -> dict[str, str]:
    """Each experiment's figure of its map (the starts it reaches, or the step optimum's classes) and, where
    it has one, of its gap over the grid (``gap_<map>``)."""
    figs = {}
    for e in experiments:
        if e.figure is None or e.map not in maps:
            continue
        r = maps[e.map]
        if e.plot == "classes":
            fig = plot_classes(s, r)
        else:
            fig = plot_feasibility(s, r, f"{e.map}: feasible from {r.success_rate * 100:.1f} % of {len(r.rows)} "
                                         "starts")
        figs[e.figure] = _save(save_figure(fig, out / f"{e.figure}.png"), out)
        if e.gap_figure:
            figs[f"gap_{e.map}"] = _save(save_figure(plot_gap_map(s, r), out / f"gap_{e.map}.png"), out)
    return figs


def plans_from_start(s: Scenario, experiments: list[Experiment], agents: dict) -> dict[str, Plan]:
    """Each experiment of the table planned from the scenario's start (with its own heading rule)."""
    out = {}
    for e in experiments:
        if e.in_table:
            start = s if e.heading is None else dataclasses.replace(s, start_heading=e.heading)
            out[e.label] = plan(start, e.method, **e.planner_options(agents))
    return out


def example_figures(s: Scenario, experiments: list[Experiment], plans: dict[str, Plan], agents: dict,
                    out: Path) -> dict[str, str]:
    """The example paths of the two DDPG agents (Figs. 7-8), the overlay of every experiment at the
    scenario's heading from its start, and PS's two speed models (Fig. 9)."""
    starts = _example_starts(s)
    steps = 2 * s.max_steps
    figs = {}
    for key, name, label in (("fig7_examples_specialised", "specialised", "DDPG specialised agent"),
                             ("fig8_examples_general", "general", "DDPG general agent")):
        paths = plan_many(s, starts, agents[name].info.algo, agent=agents[name], steps=steps)
        figs[key] = _save(save_figure(plot_examples(s, paths, label), out / f"{key}.png"), out)
    overlay = {e.label: plans[e.label] for e in experiments if e.in_table and e.heading is None}
    figs["overlay"] = _save(save_figure(plot_overlay(s, overlay, f"every planner from {s.start}"),
                                        out / "overlay.png"), out)
    if PS_FIXED in plans and PS_MAX in plans:
        figs["fig9_ps"] = _save(save_figure(plot_ps_models(s, plans[PS_FIXED], plans[PS_MAX]),
                                            out / "fig9_ps.png"), out)
    return figs
