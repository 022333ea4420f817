"""report.md and a self-contained report.html (figures inlined) from the results of a reproduction."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any


def sections(results: dict[str, Any]) -> list[tuple[str, list[str]]]:
    """The report's sections: (title, figure keys), each experiment's figures where its entry in
    ``results["experiments"]`` puts them; the turn-limited section names the scenario's turn radius."""
    rho = results.get("turn_radius")
    entries = results.get("experiments", [])

    def figures(section: str) -> list[str]:
        return [e["figure"] for e in entries if e["figure"] and e["section"] == section]

    turn = (f"The turn-limited vehicle (turn radius {rho:.1f}, starting towards the goal): exact and PS"
            if rho else "The turn-limited vehicle")
    return [
        ("Reward heat map (Fig. 2)", ["fig2_heatmap"]),
        ("Specialised DDPG agent, stage 1 and stage 2 (Figs. 3-4)", ["fig3_stage1", "fig4_stage2"]),
        ("Feasibility maps (Figs. 5-6, the other planners, and the step vehicle's own feasible set, proven)",
         figures("maps")),
        (turn, figures("turn-limited")),
        ("Gap to the exact optimum of each method's own vehicle over the grid",
         [e["gap_figure"] for e in entries if e["gap_figure"]]),
        ("Example paths (Figs. 7-8) and every planner from the start",
         ["fig7_examples_specialised", "fig8_examples_general", "overlay"]),
        ("Pseudo-spectral paths, both speed models (Fig. 9)", ["fig9_ps"]),
        ("The heading-general agent over start headings, against the step vehicle's feasible set at each",
         ["headings_summary", "headings_panels"]),
    ]


def _fmt(v, spec: str, unit: str = "") -> str:
    return "-" if v is None else f"{v:{spec}}{unit}"


def _own(r: dict[str, Any]) -> str:
    """The gap to the optimum of the method's own vehicle, in words."""
    if r["own_vehicle"] != "step":
        reference = "exact" if r.get("own_exact_proven", True) else "shortest found, not proven"
        return _fmt(None if r["own_gap"] is None else r["own_gap"] * 100, "+.3f",
                    f" % ({r['own_vehicle']} vehicle, {reference})")
    if r["steps"] is None:
        return "-"
    if r["optimal_proven"]:
        return f"optimal (proven): {r['steps']} steps"
    if r["steps_gap"] is not None:
        gap = r["steps_gap"]
        return f"+{gap} step{'' if gap == 1 else 's'} ({r['steps']} against {r['own_optimum_steps']}, proven)"
    return f"{r['steps']} steps (at least {r['own_lower_bound']} proven)"


def table_rows(results: dict[str, Any]) -> list[list[str]]:
    paper = results.get("is_paper", True)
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
                     _fmt(r["training_seconds"], ".0f", " s")] + ([r["paper"] or "-"] if paper else []))
    return rows


HEADER = ["method", "travel time from the start", "against its own vehicle's optimum",
          "gap to the free vehicle's exact optimum", "gap to the exact time to the goal",
          "grid starts reached", "compute per path (grid median; rollouts batched)", "training", "paper"]


def header(results: dict[str, Any]) -> list[str]:
    """The table's header, with the scenario's start and exact time (and the paper's column on its case)."""
    sc, ex = results["scenario"], results["exact"]
    out = list(HEADER)
    out[1] = f"travel time from ({sc['start'][0]:g}, {sc['start'][1]:g})"
    out[4] = f"gap to {ex['travel_time']:.4f} s"
    return out if results.get("is_paper", True) else out[:-1]


def describe(results: dict[str, Any]) -> str:
    """One sentence on the scenario."""
    sc, ex = results["scenario"], results["exact"]
    zones = ", ".join(f"radius {z['radius']:g} at ({z['center'][0]:g}, {z['center'][1]:g})" for z in sc["zones"])
    who = "the paper's" if results.get("is_paper", True) else f"'{sc['name']}'"
    return (f"Scenario: {who} (start ({sc['start'][0]:g}, {sc['start'][1]:g}), goal ({sc['goal'][0]:g}, "
            f"{sc['goal'][1]:g}), {len(sc['zones'])} zone{'s' if len(sc['zones']) > 1 else ''}: {zones}; "
            f"|V| = {sc['speed']:g}, Ts = {sc['dt']:g}). Exact optimum: {ex['length']:.3f} long, "
            f"{ex['travel_time']:.4f} s to the goal; {ex['travel_time_to_neighbourhood']:.4f} s to its "
            f"neighbourhood (radius {sc['goal_radius']:g}). Rollout times are steps x {sc['dt']:g} s, as in the paper.")


WHY = ("Why these figures differ from the paper's: the paper compares every method with one optimum, but the "
       "agents and the pursuit controller drive the step vehicle (steps of 50, at most 30 degrees of turn a step, "
       "starting towards the goal) while the exact and PS planners drive a free vehicle that may start in any "
       "direction and turn at once. Each method is compared here with the optimum of its own vehicle: a rollout "
       "with the fewest steps that the step vehicle can take (proven by `--method step-optimum`) is optimal, whatever "
       "its gap to the free vehicle; and its feasible starts are counted against the starts from which the step "
       "vehicle can reach the goal at all (the others are proven infeasible). A third vehicle sits between the "
       "two: the turn-limited one (a Dubins car with the step vehicle's turning circle, radius 96.6, starting "
       "towards the goal), with its own exact optimum and its own PS. The exact planner lends PS its route as the "
       "initial guess and as the first mesh, the side of the zones a rollout's guess is held to, and a fallback; "
       "the rows marked (no oracle) run PS with none of it, as it must run where no exact planner exists, and "
       "the paper's PS is compared with that row.")


def speed_sentence(results: dict[str, Any]) -> str:
    """The paper's speed claim, checked one path at a time in this run."""
    sp = results.get("one_path")
    if not sp:
        return ""
    return (f"One path at a time (the start above, `nogo.plan` with each planner made once; medians in this "
            f"run, the planners' calls interleaved): the specialised agent {sp['agent_seconds'] * 1e3:.2f} ms "
            f"(its judged rollout alone {sp['path_seconds'] * 1e3:.3f} ms), PS {sp['ps_seconds'] * 1e3:.1f} ms: "
            f"PS / agent = {sp['ps_over_agent']:.0f}x ({sp['ps_over_path']:.0f}x for the rollout alone; the paper: "
            f"'hundreds of times faster'; batched over the grid the agent's per-path time in the table is smaller "
            f"still, but a vehicle plans one path).")


def smart_heading_sentence(results: dict[str, Any]) -> str:
    """Starts reached with the smart initial heading (``start_heading = "auto"``)."""
    sh = results.get("smart_heading")
    if not sh:
        return ""
    parts = ", ".join(f"{name} {v['reached']} of {v['starts']} ({100 * v['reached'] / v['starts']:.1f} %)"
                      for name, v in sh.items())
    return (f"Smart initial heading (each start headed along the first leg of the exact shortest path, "
            f"`start_heading = \"auto\"`), grid starts reached: {parts}.")


def oracle_sentence(results: dict[str, Any]) -> str:
    """What the exact planner's help is worth over the grid: each method with and without it."""
    parts = []
    for label, v in (results.get("oracle_free") or {}).items():
        a, b = v["oracle"], v["none"]
        side = v.get("other_side")
        flipped = "" if not side else (
            f"; the agent's rollout passes a zone on the other side from the optimum from {side['starts']} starts "
            f"({100 * side['share']:.1f} %), where PS without the exact planner ends {_pct(side['median_gap'])} "
            f"(median; worst {_pct(side['worst_gap'])}) above it")
        parts.append(f"{label}: {b['solved']} of {b['starts']} starts solved without the exact planner "
                     f"({a['solved']} with it), {b['worse']} more than 0.1 % above the optimum, in another local "
                     f"optimum ({a['worse']} with it; worst gap {_pct(b['worst_gap'])} against "
                     f"{_pct(a['worst_gap'])}), at {v['median_ratio']:.2f} times the median compute a path"
                     + flipped)
    return ("Without the exact planner's help, over the grid: " + "; ".join(parts) + ".") if parts else ""


def _pct(value) -> str:
    return "-" if value is None else f"{value * 100:+.3f} %"


def heading_general_sentence(results: dict[str, Any]) -> str:
    """The heading-general agent over (start, heading) pairs and at the goal heading."""
    hg = results.get("heading_general")
    if not hg:
        return ""
    worst = min(hg["per_heading"], key=lambda h: h["reached"] / h["feasible"] if h["feasible"] else 1.0)
    at_goal = hg["at_goal"]
    return (f"Heading-general agent (trained from random start headings as well as positions): "
            f"{hg['pairs_reached']} of the {hg['pairs_feasible']} (start, heading) pairs of the grid x "
            f"{hg['headings']} headings that the step vehicle can reach ({100 * hg['share']:.1f} %; "
            f"{hg['unknown']} pairs undecided); worst heading {math.degrees(worst['heading']):.1f} deg "
            f"({100 * worst['reached'] / max(worst['feasible'], 1):.1f} %); headed at the goal "
            f"{_of(at_goal)}." + _critic_clause(hg))


def _critic_clause(hg: dict[str, Any]) -> str:
    cs = hg.get("critic_search")
    if not cs:
        return ""
    return (f" With the critic's choice among the actor's turn and {cs['turns']} evenly spread ones at each step "
            f"(`critic_search`): {cs['pairs_reached']} of the {hg['pairs_feasible']} pairs "
            f"({100 * cs['share']:.1f} %); headed at the goal {_of(cs['at_goal'])}.")


def _of(counts: dict[str, int]) -> str:
    """'reached of feasible (share %)'."""
    return f"{counts['reached']} of {counts['feasible']} ({100 * counts['reached'] / max(counts['feasible'], 1):.1f} %)"


def markdown(results: dict[str, Any]) -> str:
    head = header(results)
    lines = [f"# nogo reproduction: RL vs optimal control around no-go zones ({results['scenario']['name']})", "",
             describe(results), "", WHY, "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in table_rows(results)]
    lines += ["", speed_sentence(results), "", oracle_sentence(results), "", smart_heading_sentence(results), "",
              heading_general_sentence(results), "",
              f"Budgets: {results['budgets']}. Total time {results['seconds']:.0f} s.", ""]
    for title, keys in sections(results):
        lines += [f"## {title}", ""]
        lines += [f"![{k}]({results['figures'][k]})" for k in keys if k in results["figures"]]
        lines.append("")
    return "\n".join(lines)


def html_page(results: dict[str, Any], folder: Path) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header(results))
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
                   for row in table_rows(results))
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>nogo reproduction</title>",
             "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:4px 8px}img{max-width:100%;margin:6px 0}</style></head><body>",
             f"<h1>nogo reproduction: RL vs optimal control around no-go zones "
             f"({html.escape(results['scenario']['name'])})</h1>",
             f"<p>{html.escape(describe(results))}</p>", f"<p>{html.escape(WHY)}</p>",
             f"<table><tr>{head}</tr>{body}</table>", f"<p>{html.escape(speed_sentence(results))}</p>",
             f"<p>{html.escape(oracle_sentence(results))}</p>",
             f"<p>{html.escape(smart_heading_sentence(results))}</p>",
             f"<p>{html.escape(heading_general_sentence(results))}</p>"]
    for title, keys in sections(results):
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
