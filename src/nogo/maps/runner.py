"""Feasibility and optimality maps (the paper's Figs. 5-6): every grid start, any registered planner, one table.

For each start outside the zones: success, reason, travel time, the exact optimum and the gap to it (for a
rollout, which stops at the goal's neighbourhood, the optimum to that neighbourhood), compute time. Every
plan comes from :func:`nogo.planners.plan_many`, so every row was judged on its segments; the map only
records. With a folder, rows are written as they come (:mod:`nogo.maps.folder`), so an interrupted map is
resumed by running the same command again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nogo.errors import NogoError
from nogo.maps.executor import Executor, SerialExecutor, chunked
from nogo.maps.folder import COLUMNS, MapFolder, MapRow, read_table
from nogo.planners.base import check_zones, plan_many
from nogo.planners.base import method as registered
from nogo.reference import free_reference, own_reference, reference_label
from nogo.reference import gap as reference_gap
from nogo.result import Plan
from nogo.scenario import AUTO_HEADING, MAX_MAGNITUDE, Scenario, check_steps, scenario_from_dict
from nogo.validation import check_number, check_whole

MAX_GRID_POINTS = 1_000_001
"""Largest grid (starts) a map may have: 1001 x 1001."""

__all__ = ["COLUMNS", "GOAL_HEADING", "MapResult", "MapRow", "MapSpec", "grid_starts", "map_settings", "read_table",
           "run_map"]


GOAL_HEADING = "goal"
"""A map's heading rule that ignores the scenario's ``start_heading`` (the default rule: at the goal)."""


@dataclass(frozen=True)
class MapSpec:
    """What a map is of: the method with its options, the grid and the start heading."""

    method: str
    extent: float = 500.0
    """The grid covers a square of half-width ``extent`` round ``center`` (the paper: [-500, 500]^2)."""
    spacing: float = 20.0
    """Grid spacing (the paper: 20, so 51 x 51 points)."""
    heading: float | str | None = None
    """Start heading, radians; None: the scenario's ``start_heading``; ``"goal"`` (:data:`GOAL_HEADING`): the
    default rule whatever the scenario says (step vehicles point at the goal, the free vehicle is free);
    ``"auto"``: along the first leg of the free vehicle's exact shortest path from each start (a smart initial
    heading)."""
    steps: int | None = None
    """Rollout length for agents and the pursuit controller; None: twice the scenario's max_steps."""
    options: dict[str, Any] = field(default_factory=dict)
    """Planner options: fields of the method's config (``speed``, ``agent`` ...)."""
    chunk: int = 40
    """Starts per unit of work sent to an executor (planners that solve one start at a time)."""
    center: tuple[float, float] = (0.0, 0.0)
    """Centre of the grid."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "method", registered(self.method).name)  # an old name resolves to its new one
        if len(self.center) != 2:
            raise NogoError(f"center must be [x, y], got {self.center!r}")
        for v in self.center:
            check_number("center", v, -MAX_MAGNITUDE, MAX_MAGNITUDE)
        for name in ("extent", "spacing"):
            check_number(name, getattr(self, name))
        if self.spacing > 2 * self.extent:
            raise NogoError(f"spacing {self.spacing:g} leaves fewer than 2 grid points across [-{self.extent:g}, "
                            f"{self.extent:g}]")
        n = round(2 * self.extent / self.spacing) + 1
        if n * n > MAX_GRID_POINTS:
            raise NogoError(f"a grid of {n} x {n} starts is larger than {MAX_GRID_POINTS:,}: raise spacing or "
                            "lower extent")
        if isinstance(self.heading, str) and self.heading not in (AUTO_HEADING, GOAL_HEADING):
            raise NogoError(f"heading must be {GOAL_HEADING!r}, {AUTO_HEADING!r} or a number of radians, got "
                            f"{self.heading!r}")
        if self.heading is not None and not isinstance(self.heading, str):
            check_number("heading", self.heading, -math.inf, math.inf)
        check_steps(self.steps)
        check_whole("chunk", self.chunk)


@dataclass
class MapResult:
    spec: MapSpec
    xs: np.ndarray
    rows: list[MapRow]
    seconds: float

    @property
    def ys(self) -> np.ndarray:
        """The grid's y values (the grid is square: the x values moved to the centre's y)."""
        return self.xs - self.spec.center[0] + self.spec.center[1]

    def grid(self, column: str) -> np.ndarray:
        """A column as a (ny, nx) array, nan where no start (inside a zone)."""
        out = np.full((len(self.xs), len(self.xs)), np.nan)
        for r in self.rows:
            out[r.iy, r.ix] = float(getattr(r, column))
        return out

    @property
    def reference(self) -> str:
        """What the ``exact_time`` column holds (:func:`nogo.reference.reference_label`)."""
        return reference_label(self.spec.method, self.spec.options)

    @property
    def success_rate(self) -> float:
        return float(np.mean([r.success for r in self.rows])) if self.rows else math.nan


def grid_starts(scenario: Scenario, extent: float, spacing: float, center=(0.0, 0.0)):
    """The x values of the grid and its starts outside every zone (and its edge), with their indices."""
    n = round(2 * extent / spacing) + 1
    xs = center[0] + np.linspace(-extent, extent, n)
    gx, gy = np.meshgrid(xs, center[1] + np.linspace(-extent, extent, n))
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    idx = np.column_stack([np.tile(np.arange(n), n), np.repeat(np.arange(n), n)])
    centers = np.array([z.center for z in scenario.zones])
    radii = np.array([z.radius for z in scenario.zones])
    free = (np.linalg.norm(pts[:, None] - centers[None], axis=-1) > radii).all(axis=1)
    return xs, pts[free], idx[free]


def planner_options(scenario: Scenario, spec: MapSpec) -> dict[str, Any]:
    """The options the planner is made with: the spec's, and for rollouts the map's step count."""
    options = dict(spec.options)
    config_fields = {f.name for f in dataclasses.fields(registered(spec.method).config_class())}
    if "steps" in config_fields:
        options["steps"] = spec.steps or 2 * scenario.max_steps
    elif spec.steps is not None:
        raise NogoError(f"steps applies to rollouts (agents, pursuit), not to method {spec.method!r}")
    return options


def map_settings(scenario: Scenario, spec: MapSpec) -> dict[str, Any]:
    """What a map's numbers depend on, resolved: the scenario, the grid, the heading and the planner's whole
    config with defaults filled in; an agent counts by its content, not by its path. Two runs with equal
    settings compute the same map, however their options were spelled."""
    options = planner_options(scenario, spec)
    agent = options.pop("agent", None)
    config = registered(spec.method).config_class()(**options)
    settings = {"scenario": scenario.to_dict(), "method": spec.method, "extent": float(spec.extent),
                "spacing": float(spec.spacing), "heading": spec.heading, "config": _plain(dataclasses.asdict(config))}
    if tuple(spec.center) != (0.0, 0.0):
        settings["center"] = [float(v) for v in spec.center]
    if agent is not None:
        settings["agent_sha256"] = _agent_digest(agent)
    return settings


def _agent_digest(agent) -> str:
    path = agent if isinstance(agent, (str, Path)) else getattr(agent, "path", None)
    if path is None or not Path(path).is_file():
        raise NogoError(f"agent file {str(path)!r} not found")
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _plain(value):
    if isinstance(value, Plan):
        return f"plan ({value.method})"
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def run_map(scenario: Scenario, spec: MapSpec, out: str | Path | None = None, executor: Executor | None = None,
            progress: Callable[[int, int], None] | None = None) -> MapResult:
    """Run (or resume) a map; with ``out``, write map.json, map.csv (locked while running) and map.npz."""
    t0 = time.perf_counter()
    check_zones(scenario, spec.method)
    xs, starts, idx = grid_starts(scenario, spec.extent, spec.spacing, spec.center)
    if len(starts) == 0:
        raise NogoError(f"no start of the grid ({len(xs)} x {len(xs)} round {list(spec.center)}, spacing "
                        f"{spec.spacing:g}) lies outside the zones: nothing to map")
    job = _PlanJob(scenario.to_dict(), spec.method, spec.heading, planner_options(scenario, spec), spec.chunk)
    if out is None:
        rows = _compute(job, starts, idx, range(len(starts)), executor, progress, sink=None, done=[])
        return MapResult(spec, xs, sorted(rows, key=lambda r: (r.iy, r.ix)), time.perf_counter() - t0)
    with MapFolder(out, map_settings(scenario, spec)) as folder:
        have = {(r.ix, r.iy) for r in folder.rows}
        todo = [i for i in range(len(starts)) if (int(idx[i, 0]), int(idx[i, 1])) not in have]
        _compute(job, starts, idx, todo, executor, progress, sink=folder.append, done=list(folder.rows))
        rows = sorted(folder.rows, key=lambda r: (r.iy, r.ix))
    result = MapResult(spec, xs, rows, time.perf_counter() - t0)
    _save_arrays(Path(out), result)
    return result


def _compute(job, starts, idx, todo, executor, progress, sink, done: list) -> list[MapRow]:
    todo = list(todo)
    rows = done
    if not todo:
        return rows
    if registered(job.method).vectorised:
        batches = iter([job([(tuple(starts[i]), (int(idx[i, 0]), int(idx[i, 1]))) for i in todo])])
    else:
        chunks = chunked([(tuple(starts[i]), (int(idx[i, 0]), int(idx[i, 1]))) for i in todo], job.chunk)
        batches = (batch for _, batch in (executor or SerialExecutor()).run(job, chunks))
    for batch in batches:
        rows.extend(batch)
        if sink is not None:
            sink(batch)
        if progress:
            progress(len(rows), len(starts))
    return rows


@dataclass(frozen=True)
class _PlanJob:
    """Plans and rows for a chunk of starts; picklable, so it runs the same in a worker process."""

    scenario: dict
    method: str
    heading: float | str | None
    options: dict
    chunk: int = 40

    def __call__(self, chunk) -> list[MapRow]:
        s = scenario_from_dict(self.scenario)
        if self.heading is not None:  # the map's heading rule replaces the scenario's
            s = dataclasses.replace(s, start_heading=None if self.heading == GOAL_HEADING else self.heading)
        starts = np.array([start for start, _ in chunk], dtype=float)
        # every planner starts as the scenario says (nogo.vehicles.step.initial_headings)
        plans = plan_many(s, starts, self.method, **self.options)
        best = self._optimum(s, starts, plans)
        return [_row(ij, start, p, b) for (start, ij), p, b in zip(chunk, plans, best, strict=False)]

    def _optimum(self, s: Scenario, starts: np.ndarray, plans: list[Plan]) -> np.ndarray:
        """Each start's exact time of the free vehicle to the neighbourhood for a rollout (its own vehicle's
        optimum, in steps, is the step-optimum map's), and of the path's own vehicle to its end for a path
        (:mod:`nogo.reference`)."""
        if registered(self.method).stops_at_goal:
            refs = free_reference(s, self.method, self.options, starts)
        else:
            refs = own_reference(s, self.method, self.options, starts)
        return np.array([r.time for r in refs], dtype=float)


def _row(ij, xy, p: Plan, exact_time: float) -> MapRow:
    ok = bool(p.success)
    gap = reference_gap(p.travel_time, exact_time) if ok else math.nan
    steps, bound = p.details.get("steps"), p.details.get("steps_lower_bound")
    return MapRow(int(ij[0]), int(ij[1]), float(xy[0]), float(xy[1]), ok, p.reason,
                  float(p.travel_time) if ok else math.nan, float(exact_time), float(gap), float(p.compute_seconds),
                  math.nan if steps is None else float(steps), math.nan if bound is None else float(bound),
                  str(p.details.get("class", "")))


def _save_arrays(folder: Path, result: MapResult) -> None:
    np.savez(folder / "map.npz", xs=result.xs, success=result.grid("success"),
             travel_time=result.grid("travel_time"), exact_time=result.grid("exact_time"), gap=result.grid("gap"),
             compute_seconds=result.grid("compute_seconds"))
