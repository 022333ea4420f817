"""Feasibility and optimality maps (the paper's Figs. 5-6): every grid start, every planner, one table.

For each start outside the zones: success, reason, travel time, the exact optimum and the gap to it (for a
rollout, which stops at the goal's neighbourhood, the optimum to that neighbourhood), compute time. Rows are
written to ``DIR/map.csv`` as they come, beside ``DIR/map.json`` (the arguments), so an interrupted map is
resumed by running the same command again.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from nogo.errors import NogoError
from nogo.maps.executor import Executor, SerialExecutor, chunked
from nogo.planners.exact import exact_lengths, exact_lengths_to_neighbourhood
from nogo.scenario import Scenario, scenario_from_dict

COLUMNS = ("ix", "iy", "x", "y", "success", "reason", "travel_time", "exact_time", "gap", "compute_seconds")
ROLLOUT_METHODS = ("ddpg", "td3", "sac", "pursuit")


@dataclass(frozen=True)
class MapSpec:
    """What a map is of: the method with its options, the grid and the start heading."""

    method: str
    extent: float = 500.0
    """The grid covers [-extent, extent]^2 around the origin (the paper: 1000 x 1000)."""
    spacing: float = 20.0
    """Grid spacing (the paper: 20, so 51 x 51 points)."""
    heading: float | None = None
    """Start heading, radians; None: pointing at the goal."""
    steps: int | None = None
    """Rollout length for agents and the pursuit controller; None: twice the scenario's max_steps."""
    options: dict[str, Any] = field(default_factory=dict)
    """Planner options (``speed``, ``agent`` ...)."""
    chunk: int = 40
    """Starts per unit of work sent to an executor (pseudo-spectral)."""


@dataclass
class MapResult:
    spec: MapSpec
    xs: np.ndarray
    rows: list[dict[str, Any]]
    seconds: float

    def grid(self, column: str) -> np.ndarray:
        """A column as a (ny, nx) array, nan where no start (inside a zone)."""
        out = np.full((len(self.xs), len(self.xs)), np.nan)
        for r in self.rows:
            v = r[column]
            out[r["iy"], r["ix"]] = float(v) if v not in (None, "") else np.nan
        return out

    @property
    def success_rate(self) -> float:
        return float(np.mean([bool(r["success"]) for r in self.rows])) if self.rows else math.nan


def grid_starts(scenario: Scenario, extent: float, spacing: float):
    """Axis values and the grid starts outside every zone (and its edge), with their indices."""
    n = int(round(2 * extent / spacing)) + 1
    xs = np.linspace(-extent, extent, n)
    gx, gy = np.meshgrid(xs, xs)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    idx = np.column_stack([np.tile(np.arange(n), n), np.repeat(np.arange(n), n)])
    centers = np.array([z.center for z in scenario.zones])
    radii = np.array([z.radius for z in scenario.zones])
    free = (np.linalg.norm(pts[:, None] - centers[None], axis=-1) > radii).all(axis=1)
    return xs, pts[free], idx[free]


def run_map(scenario: Scenario, spec: MapSpec, out: str | Path | None = None, executor: Executor | None = None,
            progress: Callable[[int, int], None] | None = None) -> MapResult:
    """Run (or resume) a map; with ``out``, write map.json, map.csv, map.npz as it goes."""
    t0 = time.perf_counter()
    xs, starts, idx = grid_starts(scenario, spec.extent, spec.spacing)
    folder = Path(out) if out else None
    done = _resume(folder, scenario, spec) if folder else {}
    todo = [i for i in range(len(starts)) if (int(idx[i, 0]), int(idx[i, 1])) not in done]
    rows = list(done.values())
    writer = _Writer(folder) if folder else None
    try:
        for batch in _batches(scenario, spec, starts, idx, todo, executor or SerialExecutor()):
            rows.extend(batch)
            if writer:
                writer.write(batch)
            if progress:
                progress(len(rows), len(starts))
    finally:
        if writer:
            writer.close()
    rows.sort(key=lambda r: (r["iy"], r["ix"]))
    result = MapResult(spec, xs, rows, time.perf_counter() - t0)
    if folder:
        _save_arrays(folder, result)
    return result


def _batches(scenario, spec, starts, idx, todo, executor):
    if not todo:
        return
    if spec.method == "ps":
        chunks = chunked([(tuple(starts[i]), (int(idx[i, 0]), int(idx[i, 1]))) for i in todo], spec.chunk)
        job = _PSJob(scenario.to_dict(), spec.heading, dict(spec.options))
        for _, rows in executor.run(job, chunks):
            yield rows
        return
    yield _in_process(scenario, spec, starts[todo], idx[todo])


def _in_process(scenario: Scenario, spec: MapSpec, starts: np.ndarray, idx: np.ndarray) -> list[dict]:
    """Exact (vectorised) and rollouts (one batch) run here; they take milliseconds."""
    t0 = time.perf_counter()
    s = scenario if spec.heading is None else dataclasses.replace(scenario, start_heading=spec.heading)
    if spec.method == "exact" and not _exact_is_vectorised(s):
        from nogo.planners import plan
        plans = [plan(s.with_start(*p), "exact") for p in starts]
        return [_row(i, p, q.success, q.reason, q.travel_time, q.travel_time, q.compute_seconds)
                for i, p, q in zip(idx, starts, plans)]
    if spec.method == "exact":
        lengths = exact_lengths(s, starts)
        seconds = (time.perf_counter() - t0) / len(starts)
        return [_row(i, p, bool(np.isfinite(L)), "reached" if np.isfinite(L) else "unreachable",
                     L / s.speed, L / s.speed, seconds) for i, p, L in zip(idx, starts, lengths)]
    from nogo.planners import make_planner
    planner = make_planner(spec.method, steps=spec.steps or 2 * s.max_steps, **spec.options)
    plans = planner.plan_many(s, starts)
    best = exact_lengths_to_neighbourhood(s, starts) / s.speed
    seconds = (time.perf_counter() - t0) / len(starts)
    return [_row(i, st, p.success, p.reason, p.travel_time, b, seconds) for i, st, p, b in
            zip(idx, starts, plans, best)]


def _exact_is_vectorised(s: Scenario) -> bool:
    """One zone inside the bounds: every shortest path stays in the hull of start, goal and zone, so inside
    the bounds, and the closed form alone decides success."""
    if len(s.zones) != 1:
        return False
    (x0, x1), (y0, y1) = s.bounds
    (cx, cy), r = s.zones[0].center, s.zones[0].radius
    return x0 <= cx - r and cx + r <= x1 and y0 <= cy - r and cy + r <= y1


@dataclass(frozen=True)
class _PSJob:
    """One chunk of pseudo-spectral solves; picklable, builds its planner (and NLP) once per process."""

    scenario: dict
    heading: float | None
    options: dict

    def __call__(self, chunk):
        from nogo.planners import plan
        from nogo.planners.ps import PSPlanner
        s = scenario_from_dict(self.scenario)
        if self.heading is not None:
            s = dataclasses.replace(s, start_heading=self.heading)
        planner = PSPlanner(**self.options)
        rows = []
        for start, ij in chunk:
            scenario = s.with_start(*start)
            p = plan(scenario, planner=planner)
            best = float(exact_lengths(scenario, [start])[0]) / s.speed
            rows.append(_row(ij, start, p.success, p.reason, p.travel_time, best, p.compute_seconds))
        return rows


def _row(ij, xy, success, reason, travel_time, exact_time, seconds) -> dict[str, Any]:
    ok = bool(success)
    gap = travel_time / exact_time - 1 if ok and exact_time > 0 else (0.0 if ok else math.nan)
    return {"ix": int(ij[0]), "iy": int(ij[1]), "x": float(xy[0]), "y": float(xy[1]), "success": ok,
            "reason": reason, "travel_time": float(travel_time) if ok else math.nan,
            "exact_time": float(exact_time), "gap": float(gap), "compute_seconds": float(seconds)}


# ---- files ---------------------------------------------------------------------------------------------


def _meta(scenario: Scenario, spec: MapSpec) -> dict:
    """What a map folder was made with; an agent counts by its content, not only its path."""
    meta = {"scenario": scenario.to_dict(), "spec": dataclasses.asdict(spec)}
    agent = spec.options.get("agent")
    if isinstance(agent, (str, Path)) and Path(agent).is_file():
        meta["agent_sha256"] = hashlib.sha256(Path(agent).read_bytes()).hexdigest()
    return meta


def _resume(folder: Path, scenario: Scenario, spec: MapSpec) -> dict:
    folder.mkdir(parents=True, exist_ok=True)
    meta_file, table = folder / "map.json", folder / "map.csv"
    meta = json.loads(json.dumps(_meta(scenario, spec)))
    if meta_file.is_file():
        if json.loads(meta_file.read_text()) != meta:
            raise NogoError(f"{str(folder)!r} holds a map made with other arguments; choose another --out "
                            "or remove it")
    else:
        meta_file.write_text(json.dumps(meta, indent=1))
        table.unlink(missing_ok=True)
    return {(r["ix"], r["iy"]): r for r in read_table(table)} if table.is_file() else {}


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """Rows of a map.csv, typed (a half-written last line from an interruption is skipped)."""
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            try:
                rows.append({"ix": int(r["ix"]), "iy": int(r["iy"]), "x": float(r["x"]), "y": float(r["y"]),
                             "success": r["success"] == "True", "reason": r["reason"],
                             "travel_time": float(r["travel_time"]), "exact_time": float(r["exact_time"]),
                             "gap": float(r["gap"]), "compute_seconds": float(r["compute_seconds"])})
            except (TypeError, ValueError, KeyError):
                continue
    return rows


class _Writer:
    def __init__(self, folder: Path):
        path = folder / "map.csv"
        new = not path.is_file() or path.stat().st_size == 0
        self.f = open(path, "a", newline="")
        self.w = csv.DictWriter(self.f, fieldnames=COLUMNS)
        if new:
            self.w.writeheader()

    def write(self, rows) -> None:
        self.w.writerows(rows)
        self.f.flush()

    def close(self) -> None:
        self.f.close()


def _save_arrays(folder: Path, result: MapResult) -> None:
    np.savez(folder / "map.npz", xs=result.xs, success=result.grid("success"),
             travel_time=result.grid("travel_time"), exact_time=result.grid("exact_time"), gap=result.grid("gap"),
             compute_seconds=result.grid("compute_seconds"))
