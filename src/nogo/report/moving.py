"""``nogo reproduce --moving``: every planner in closed loop against zones that move and appear, on the moving
built-ins and random threat scenarios of the held-out stream, beside each scenario's full-information optimum:
success, arrival time over the optimum and compute per decision against the control period, per planner; a
filmstrip of each built-in and success against the threats' speed. Each run is kept as it ends (a line of
``moving/records.jsonl``), so an interrupted reproduction goes on from where it stopped."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from nogo.errors import NogoError
from nogo.layouts import HELD_OUT
from nogo.locks import take_lock
from nogo.plots import plot_filmstrip, plot_success_by_speed, save_figure
from nogo.reference import full_information
from nogo.result import jsonable
from nogo.scenario import Scenario, builtin_names, builtin_scenario
from nogo.simulation.batch import Outcome, summarise
from nogo.simulation.deciders import Decider
from nogo.simulation.loop import Run, simulate
from nogo.threats import random_threats

PLANNERS = ("exact", "pursuit", "ps")
"""The planners every moving reproduction flies; an any-layout agent adds ``ddpg`` and ``ddpg+ps``."""
SPEED_BINS = (0.0, 0.25, 0.5, 0.75, 1.0)
"""The fastest zone's speed over the vehicle's, binned for the success-by-speed figure."""
THREATS = {"quick": 20, "full": 500}
"""Random threat scenarios of each size."""


def reproduce_moving(out: str | Path, size: str = "quick", seed: int = 1, any_layout: str | Path | None = None,
                     log=print) -> dict[str, Any]:
    """Fly every planner on every scenario (one scenario at a time, every planner in turn), write
    ``moving.md`` and ``moving.json`` in ``out`` with the figures, and return the results."""
    out = Path(out)
    folder = moving_folder(out)
    lock = take_lock(folder / ".lock", "this moving reproduction")
    try:
        planners = {m: {} for m in PLANNERS}
        if any_layout is not None:
            planners.update({"ddpg": {"agent": str(any_layout)}, "ddpg+ps": {"agent": str(any_layout)}})
        scenarios = [builtin_scenario(n) for n in builtin_names(moving=True)] + random_threats(THREATS[size], seed,
                                                                                                 HELD_OUT)
        for m, options in planners.items():  # an agent that cannot fly these is refused before any work
            Decider(m, options, scenarios[0])
        records = _fly_all(scenarios, planners, folder / "records.jsonl", log)
    finally:
        if lock is not None:
            lock.close()
    results = _results(scenarios, planners, records, size, seed)
    results["figures"] = _figures(scenarios, planners, records, results, out)
    (out / "moving.json").write_text(json.dumps(jsonable(results), indent=1))
    (out / "moving.md").write_text(markdown(results))
    log(f"moving reproduction written to {out}/: moving.md, moving.json")
    return results


def moving_folder(out: Path) -> Path:
    """``out/moving``, made where missing; a clear error where it cannot be."""
    folder = out / "moving"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise NogoError(f"cannot make the output folder {str(folder)!r}: {exc.strerror or exc}") from None
    return folder


def _fly_all(scenarios: list[Scenario], planners: dict, path: Path, log) -> dict[tuple[str, str], dict]:
    """Every (scenario, planner) run and every reference, read back from ``path`` where done, flown and
    appended where not."""
    done: dict[tuple[str, str], dict] = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:  # a line cut short by an interruption: flown again
                continue
            done[(r["scenario"], r["method"])] = r
    with path.open("a") as f:
        for k, s in enumerate(scenarios):
            todo = [m for m in ("reference", *planners) if (s.name, m) not in done]
            for m in todo:
                record = _reference_record(s) if m == "reference" else _run_record(s, simulate(s, m, planners[m]))
                done[(s.name, m)] = record
                f.write(json.dumps(jsonable(record)) + "\n")
                f.flush()
            if todo:
                log(f"  {k + 1}/{len(scenarios)} {s.name}: " + ", ".join(
                    f"{m} {'reached' if done[(s.name, m)]['success'] else done[(s.name, m)]['reason']}"
                    for m in planners))
    return done


def _reference_record(s: Scenario) -> dict:
    ref = full_information(s, to="neighbourhood")
    return {"scenario": s.name, "method": "reference", "success": ref.plan.success, "reason": ref.plan.reason,
            "time": ref.time, "lower_bound": ref.lower_bound, "seconds": ref.plan.compute_seconds,
            "points": ref.plan.points, "times": ref.plan.times}


def _run_record(s: Scenario, run: Run) -> dict:
    return {"scenario": s.name, "method": run.method, "success": run.success, "reason": run.reason,
            "arrival_time": run.arrival_time, "decision_seconds": run.decision_seconds,
            "deadline_misses": run.deadline_misses, "failed_decisions": run.failed_decisions,
            "points": run.points, "times": run.times}


def _outcome(run: dict, ref: dict) -> Outcome:
    arrival, best = run["arrival_time"], ref["time"]
    ok = run["success"] and best is not None and math.isfinite(best) and best > 0
    return Outcome(bool(ref["success"]), bool(run["success"]), arrival / best - 1 if ok else math.nan,
                   np.asarray(run["decision_seconds"], float), int(run["deadline_misses"]),
                   int(run.get("failed_decisions", 0)))


def fastest_zone(s: Scenario) -> float:
    """The fastest zone's speed over the vehicle's."""
    return max((math.hypot(*z.velocity) for z in s.zones), default=0.0) / s.speed


def _results(scenarios, planners, records, size: str, seed: int) -> dict[str, Any]:
    refs = [records[(s.name, "reference")] for s in scenarios]
    speeds = [fastest_zone(s) for s in scenarios]
    rows = {}
    for m in planners:
        outcomes = [_outcome(records[(s.name, m)], ref) for s, ref in zip(scenarios, refs, strict=True)]
        rows[m] = {**summarise(outcomes).to_dict(), "success_by_speed": success_by_speed(outcomes, speeds)}
    ref_ok = [r for r in refs if r["success"]]
    reference = {"solved": len(ref_ok) / len(refs),
                 "bound_gap_median": float(np.median([r["time"] / r["lower_bound"] - 1 for r in ref_ok]))
                 if ref_ok else math.nan,
                 "median_s": float(np.median([r["seconds"] for r in refs]))}
    return {"size": size, "seed": seed, "scenarios": len(scenarios), "speed_bins": list(SPEED_BINS),
            "period": scenarios[0].dt if scenarios else math.nan, "planners": rows, "reference": reference,
            "winners": winners(rows)}


def success_by_speed(outcomes: list[Outcome], speeds) -> list[float | None]:
    """The share of the solvable scenarios reached in each bin of :data:`SPEED_BINS` of the fastest zone's speed
    (``speeds``, one a scenario; None: no solvable scenario in the bin)."""
    bins = np.clip(np.digitize(speeds, SPEED_BINS) - 1, 0, len(SPEED_BINS) - 2)
    out = []
    for k in range(len(SPEED_BINS) - 1):
        solvable = [o for o, b in zip(outcomes, bins, strict=True) if b == k and o.solvable]
        out.append(sum(o.reached for o in solvable) / len(solvable) if solvable else None)
    return out


def winners(rows: dict[str, dict]) -> dict[str, str]:
    """Which planner wins on success (the highest share), on arrival time (the smallest median gap) and on
    compute (the smallest p99 decision time)."""
    def best(key, sign):
        usable = {m: r[key] for m, r in rows.items() if r[key] is not None and math.isfinite(r[key])}
        return min(usable, key=lambda m: sign * usable[m]) if usable else "-"
    return {"success": best("success", -1), "arrival": best("arrival_gap_median", 1),
            "compute": best("decision_p99", 1)}


def _figures(scenarios, planners, records, results, out: Path) -> dict[str, str]:
    figures = {}
    for s in scenarios:
        if s.name not in builtin_names(moving=True):
            continue
        runs = [_as_run(records[(s.name, m)], m) for m in planners]
        path = save_figure(plot_filmstrip(s, runs), out / f"moving_{s.name}.png")
        figures[f"filmstrip_{s.name}"] = path.name
    by_speed = {m: r["success_by_speed"] for m, r in results["planners"].items()}
    figures["success_by_speed"] = save_figure(plot_success_by_speed(by_speed, SPEED_BINS),
                                              out / "moving_success_by_speed.png").name
    return figures


def _as_run(r: dict, method: str) -> SimpleNamespace:
    """A record as the little a filmstrip draws of a run."""
    return SimpleNamespace(method=method, success=r["success"], reason=r["reason"],
                           points=np.asarray(r["points"], float), times=np.asarray(r["times"], float),
                           arrival_time=r["arrival_time"] if r["success"] else math.nan)


def markdown(results: dict[str, Any]) -> str:
    """The moving reproduction's report."""
    period_ms = 1e3 * results["period"]
    ref = results["reference"]
    lines = ["# Threats that move and appear: every planner in closed loop", "",
             f"{results['scenarios']} scenarios: the moving built-ins and random threat scenarios of the held-out "
             f"stream (seed {results['seed']}). Each control period ({period_ms:.0f} ms) a planner sees the zones "
             "known by then; a decision that takes longer than the period is a deadline miss, and the vehicle goes "
             "on with what it had. Success is over the scenarios the full-information optimum reaches; arrival "
             "time is over that optimum's.", "",
             f"The full-information optimum (PS knowing every zone's motion from the start) reached "
             f"{ref['solved']:.1%} of the scenarios, {ref['bound_gap_median']:.2%} above the proven lower bound at "
             "the median (the static optimum without the moving zones).", "",
             "| planner | reached | arrival over the optimum (median) | decision median | p99 | max | deadline "
             "misses |", "|---|---|---|---|---|---|---|"]
    for m, r in results["planners"].items():
        lines.append(f"| {m} | {_pct(r['success'])} ({r['reached']} of {r['solvable']}) | "
                     f"{_pct(r['arrival_gap_median'], 2, sign=True)} | {_ms(r['decision_median'])} | "
                     f"{_ms(r['decision_p99'])} | {_ms(r['decision_max'])} | {r['deadline_misses']} of "
                     f"{r['decisions']} |")
    w, rows = results["winners"], results["planners"]
    lines += ["", "| on | wins | with |", "|---|---|---|",
              f"| success | {w['success']} | {_pct(rows.get(w['success'], {}).get('success'))} |",
              f"| arrival time | {w['arrival']} | {_pct(rows.get(w['arrival'], {}).get('arrival_gap_median'), 2, True)}"
              " over the optimum |",
              f"| compute | {w['compute']} | {_ms(rows.get(w['compute'], {}).get('decision_p99'))} at p99 |", "",
              "Success by the fastest zone's speed (over the vehicle's):", "",
              "| planner | " + " | ".join(f"{a:.2f}-{b:.2f}" for a, b in zip(results["speed_bins"][:-1],
                                                                         results["speed_bins"][1:], strict=True))
              + " |", "|---|" + "---|" * (len(results["speed_bins"]) - 1)]
    for m, r in rows.items():
        lines.append(f"| {m} | " + " | ".join(_pct(v) for v in r["success_by_speed"]) + " |")
    lines += ["", *[f"![{k}]({v})" for k, v in results.get("figures", {}).items()], ""]
    return "\n".join(lines)


def _pct(v, digits: int = 1, sign: bool = False) -> str:
    if v is None or not math.isfinite(v):
        return "-"
    return f"{100 * v:{'+' if sign else ''}.{digits}f} %"


def _ms(v) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{1e3 * v:.2f} ms"
