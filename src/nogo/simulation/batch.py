"""Closed-loop runs over many scenarios, each with its full-information reference where asked, on any
executor (one scenario a task; deadlines are charged per run, so workers beyond the cores skew them)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from nogo.reference import FullInformation, full_information, gap
from nogo.scenario import Scenario
from nogo.simulation.loop import Run, SimulationConfig, simulate


@dataclass(frozen=True)
class Flight:
    """One scenario's run and, where asked, its reference."""

    run: Run
    reference: FullInformation | None = None

    @property
    def arrival_gap(self) -> float:
        """How much later than the full-information optimum it arrived (nan: either failed, or no reference)."""
        if self.reference is None:
            return math.nan
        return gap(self.run.arrival_time, self.reference.time)

    def to_dict(self) -> dict[str, Any]:
        out = self.run.to_dict()
        if self.reference is not None:
            out["reference"] = {"success": self.reference.plan.success, "time": self.reference.time,
                                "lower_bound": self.reference.lower_bound, "bound_gap": self.reference.bound_gap}
            out["arrival_gap"] = self.arrival_gap
        return out


def fly(scenario: Scenario, method: str, options: dict[str, Any] | None = None,
        config: SimulationConfig | None = None, reference: bool = False) -> Flight:
    """One closed-loop run, and the full-information optimum to the goal's neighbourhood (where the run ends)
    beside it where ``reference``."""
    ref = full_information(scenario, to="neighbourhood") if reference else None
    return Flight(simulate(scenario, method, options, config), ref)


def fly_many(scenarios: list[Scenario], method: str, options: dict[str, Any] | None = None,
             config: SimulationConfig | None = None, reference: bool = False, executor=None,
             progress: Callable[[int, int], None] | None = None) -> list[Flight]:
    """:func:`fly` on every scenario (``executor``: a :mod:`nogo.maps.executor`; None: here, one after
    another), in the scenarios' order; ``progress(done, total)`` after each."""
    job = partial(fly, method=method, options=options, config=config, reference=reference)
    out: list[Flight | None] = [None] * len(scenarios)
    runs = executor.run(job, scenarios) if executor is not None else enumerate(map(job, scenarios))
    for done, (i, flight) in enumerate(runs, start=1):
        out[i] = flight
        if progress is not None:
            progress(done, len(scenarios))
    return out  # type: ignore[return-value]


@dataclass(frozen=True)
class Summary:
    """A planner's closed-loop figures over many scenarios."""

    runs: int
    solvable: int
    """Scenarios whose full-information reference reaches the goal (all, without references)."""
    reached: int
    """Runs that reached it, of the solvable ones."""
    arrival_gap_median: float
    decision_median: float
    decision_p99: float
    decision_max: float
    deadline_misses: int
    decisions: int
    failed_decisions: int = 0
    """Decisions in time that gave no new path (PS over its budget with no clear guess), the vehicle going on
    with what it had."""

    @property
    def success(self) -> float:
        return self.reached / self.solvable if self.solvable else math.nan

    @property
    def miss_share(self) -> float:
        return self.deadline_misses / self.decisions if self.decisions else 0.0

    def to_dict(self) -> dict[str, Any]:
        return {**{k: getattr(self, k) for k in self.__dataclass_fields__}, "success": self.success,
                "miss_share": self.miss_share}


@dataclass(frozen=True)
class Outcome:
    """What a summary reads of one run (a :class:`Flight`'s, or one read back from a report's records)."""

    solvable: bool
    reached: bool
    arrival_gap: float
    decision_seconds: np.ndarray
    deadline_misses: int
    failed_decisions: int = 0


def outcome(f: Flight) -> Outcome:
    return Outcome(f.reference is None or f.reference.plan.success, f.run.success, f.arrival_gap,
                   f.run.decision_seconds, f.run.deadline_misses, f.run.failed_decisions)


def summarise(flights: list[Flight] | list[Outcome]) -> Summary:
    """Success over the scenarios the reference solves, the median arrival gap over those reached, and the
    decisions' times pooled over every run."""
    rows = [f if isinstance(f, Outcome) else outcome(f) for f in flights]
    solvable = [r for r in rows if r.solvable]
    reached = [r for r in solvable if r.reached]
    gaps = [r.arrival_gap for r in reached if np.isfinite(r.arrival_gap)]
    seconds = np.concatenate([np.asarray(r.decision_seconds, float) for r in rows]) if rows else np.zeros(0)
    stat = (lambda fn: float(fn(seconds))) if len(seconds) else (lambda fn: math.nan)
    return Summary(len(rows), len(solvable), len(reached), float(np.median(gaps)) if gaps else math.nan,
                   stat(np.median), stat(lambda s: np.percentile(s, 99)), stat(np.max),
                   sum(r.deadline_misses for r in rows), len(seconds), sum(r.failed_decisions for r in rows))


__all__ = ["Flight", "Outcome", "Summary", "fly", "fly_many", "outcome", "summarise"]
