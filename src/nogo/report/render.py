"""report.md and a self-contained report.html (figures inlined) from the results of a reproduction."""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

SECTIONS = [
    ("Reward heat map (Fig. 2)", ["fig2_heatmap"]),
    ("Specialised DDPG agent, stage 1 and stage 2 (Figs. 3-4)", ["fig3_stage1", "fig4_stage2"]),
    ("Feasibility maps (Figs. 5-6, the other planners, and the step vehicle's own feasible set, proven)",
     ["fig5_feasible_specialised", "fig6_feasible_general", "feasible_ps", "feasible_exact", "feasible_pursuit",
      "vehicle_classes"]),
    ("The turn-limited vehicle (curvature at most 1 / 96.6, starting towards the goal): exact and PS",
     ["feasible_exact_turn_limited", "feasible_ps_turn_limited"]),
    ("Gap to the exact optimum of each method's own vehicle over the grid",
     ["gap_ddpg_specialised", "gap_ddpg_general", "gap_ps_fixed", "gap_ps_turn_limited", "gap_pursuit"]),
    ("Example paths (Figs. 7-8) and every planner from (400, 400)",
     ["fig7_examples_specialised", "fig8_examples_general", "overlay"]),
    ("Pseudo-spectral paths, both speed models (Fig. 9)", ["fig9_ps"]),
]


def _fmt(v, spec: str, unit: str = "") -> str:
    return "-" if v is None else f"{v:{spec}}{unit}"


def _own(r: dict[str, Any]) -> str:
    """The gap to the optimum of the method's own vehicle, in words."""
    if r["own_vehicle"] != "step":
        return _fmt(None if r["own_gap"] is None else r["own_gap"] * 100, "+.3f",
                    f" % ({r['own_vehicle']} vehicle, exact)")
    if r["steps"] is None:
        return "-"
    if r["optimal_proven"]:
        return f"optimal (proven): {r['steps']} steps"
    if r["steps_gap"] is not None:
        gap = r["steps_gap"]
        return f"+{gap} step{'' if gap == 1 else 's'} ({r['steps']} against {r['own_optimum_steps']}, proven)"
    return f"{r['steps']} steps (at least {r['own_lower_bound']} proven)"


def table_rows(results: dict[str, Any]) -> list[list[str]]:
    rows = []
    for r in results["table"]:
        share = r.get("vehicle_feasible_share")
        rows.append([r["method"], _fmt(r["travel_time"], ".4f", " s"), _own(r),
                     _fmt(None if r["gap"] is None else r["gap"] * 100, "+.3f", " %") + f" ({r['reference']})",
                     _fmt(None if r["gap_to_goal_optimum"] is None else r["gap_to_goal_optimum"] * 100, "+.3f",
                          " %"),
                     _fmt(None if r["grid_success"] is None else r["grid_success"] * 100, ".1f", " %")
                     + ("" if share is None else f" ({share * 100:.1f} % of the vehicle's feasible)"),
                     _fmt(r["compute_seconds_per_path"] * 1e3, ".3f", " ms"),
                     _fmt(r["training_seconds"], ".0f", " s"), r["paper"] or "-"])
    return rows


HEADER = ["method", "travel time from (400, 400)", "against its own vehicle's optimum",
          "gap to the free vehicle's exact optimum", "gap to 5.2675 s",
          "grid starts reached", "compute per path (grid median; rollouts batched)", "training", "paper"]


WHY = ("Why these figures differ from the paper's: the paper compares every method with one optimum, but the "
       "agents and the pursuit controller drive the step vehicle (steps of 50, at most 30 degrees of turn a step, "
       "starting towards the goal) while the exact and PS planners drive a free vehicle that may start in any "
       "direction and turn at once. Each method is compared here with the optimum of its own vehicle: a rollout "
       "with the fewest steps that the step vehicle can take (proven by `--method vehicle`) is optimal, whatever "
       "its gap to the free vehicle; and its feasible starts are counted against the starts from which the step "
       "vehicle can reach the goal at all (the others are proven infeasible). A third vehicle sits between the "
       "two: the turn-limited one (a Dubins car with the step vehicle's turning circle, radius 96.6, starting "
       "towards the goal), with its own exact optimum and its own PS.")


def markdown(results: dict[str, Any]) -> str:
    ex = results["exact"]
    lines = ["# nogo reproduction: RL vs optimal control around a no-go zone", "",
             "Scenario: the paper's (start (400, 400), goal (-200, -400), zone radius 240 at the origin, "
             "|V| = 200, Ts = 0.25). Exact optimum: "
             f"{ex['length']:.3f} long, {ex['travel_time']:.4f} s to the goal; "
             f"{ex['travel_time_to_neighbourhood']:.4f} s to its neighbourhood (radius 50). Rollout times are "
             "steps x 0.25 s, as in the paper.", "", WHY, "",
             "| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(row) + " |" for row in table_rows(results)]
    lines += ["", f"Budgets: {results['budgets']}. Total time {results['seconds']:.0f} s.", ""]
    for title, keys in SECTIONS:
        lines += [f"## {title}", ""]
        lines += [f"![{k}]({results['figures'][k]})" for k in keys if k in results["figures"]]
        lines.append("")
    return "\n".join(lines)


def html_page(results: dict[str, Any], folder: Path) -> str:
    ex = results["exact"]
    head = "".join(f"<th>{html.escape(h)}</th>" for h in HEADER)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
                   for row in table_rows(results))
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>nogo reproduction</title>",
             "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:4px 8px}img{max-width:100%;margin:6px 0}</style></head><body>",
             "<h1>nogo reproduction: RL vs optimal control around a no-go zone</h1>",
             f"<p>Exact optimum {ex['length']:.3f} long, {ex['travel_time']:.4f} s to the goal, "
             f"{ex['travel_time_to_neighbourhood']:.4f} s to its neighbourhood.</p>", f"<p>{html.escape(WHY)}</p>",
             f"<table><tr>{head}</tr>{body}</table>"]
    for title, keys in SECTIONS:
        parts.append(f"<h2>{html.escape(title)}</h2>")
        for k in keys:
            if k in results["figures"]:
                data = base64.b64encode((folder / results["figures"][k]).read_bytes()).decode()
                parts.append(f"<img alt='{k}' src='data:image/png;base64,{data}'>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_reports(folder: Path, results: dict[str, Any]) -> None:
    (folder / "report.md").write_text(markdown(results))
    (folder / "report.html").write_text(html_page(results, folder))
