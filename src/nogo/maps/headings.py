"""Maps over the start heading as well as the position: the grid x ``n`` headings, each compared with the step
vehicle's own feasible set at that heading (``nogo map --headings 16``).

One :func:`~nogo.maps.runner.run_map` per heading 2 pi k / n (k = 0 .. n - 1, wrapped to [-pi, pi)), in a
folder of its own (``heading_KK``), and the vehicle reference's map at the same heading beside it
(``vehicle/heading_KK``; the reference is the map itself when the method is ``vehicle``). Every map resumes
as a single map does, so an interrupted run continues where it stopped. The summary per heading is how many
starts the method reaches, how many the vehicle reference calls feasible (a path), infeasible (a proof) or
unknown, and how many of the feasible ones the method reaches.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nogo.errors import NogoError
from nogo.maps.executor import Executor
from nogo.maps.runner import MapResult, MapSpec, run_map
from nogo.scenario import Scenario
from nogo.validation import check_whole

MAX_HEADINGS = 360
"""Most headings one run maps."""
REFERENCE = "step-optimum"
"""The method whose map is the reference at each heading: the step vehicle's classes, with proofs."""
REFERENCE_FOLDER = "vehicle"
"""The reference's folder under a run's output (its name from before the method was renamed: old runs resume)."""
REFERENCE_OPTIONS = {"classes_only": True}
"""The reference decides classes only (no search for the fewest steps: from headings far from the exact
path's the step bound is loose and that search is what costs)."""


def grid_headings(n: int) -> np.ndarray:
    """``n`` headings evenly round the circle from 0, radians in [-pi, pi)."""
    check_whole("headings", n, 1, MAX_HEADINGS)
    h = 2 * np.pi * np.arange(n) / n
    return (h + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class HeadingSummary:
    """One heading's map against the vehicle's feasible set at that heading."""

    heading: float
    """Start heading, radians."""
    starts: int
    """Grid starts outside the zones."""
    reached: int
    """Starts the method reaches."""
    feasible: int
    """Starts the vehicle reference reaches (a judged path)."""
    infeasible: int
    """Starts the vehicle reference proves infeasible."""
    unknown: int
    """Starts the vehicle reference decides neither way."""
    reached_feasible: int
    """Vehicle-feasible starts the method reaches."""
    beyond: int
    """Starts the method reaches that the reference does not call feasible (0 unless the reference is wrong)."""

    @property
    def share(self) -> float:
        """Share of the vehicle-feasible starts the method reaches."""
        return self.reached_feasible / self.feasible if self.feasible else math.nan


@dataclass
class HeadingMaps:
    spec: MapSpec
    """The spec every heading's map shares (its ``heading`` is set per map)."""
    headings: np.ndarray
    maps: list[MapResult]
    references: list[MapResult]
    summaries: list[HeadingSummary]

    @property
    def reached(self) -> int:
        return sum(s.reached for s in self.summaries)

    @property
    def feasible(self) -> int:
        return sum(s.feasible for s in self.summaries)

    @property
    def reached_feasible(self) -> int:
        return sum(s.reached_feasible for s in self.summaries)

    @property
    def share(self) -> float:
        """Share of all vehicle-feasible (start, heading) pairs the method reaches."""
        return self.reached_feasible / self.feasible if self.feasible else math.nan

    def grid_count(self) -> np.ndarray:
        """Per grid start, the number of headings from which the method reaches the goal (nan in zones)."""
        return np.sum([m.grid("success") for m in self.maps], axis=0)


def summarise(heading: float, result: MapResult, reference: MapResult) -> HeadingSummary:
    """One heading's numbers, start by start (the two maps cover the same grid)."""
    classes = {(r.ix, r.iy): r.class_ for r in reference.rows}
    reached = {(r.ix, r.iy) for r in result.rows if r.success}
    feasible = {k for k, c in classes.items() if c == "feasible"}
    count = {c: sum(v == c for v in classes.values()) for c in ("infeasible", "unknown")}
    return HeadingSummary(float(heading), len(result.rows), len(reached), len(feasible), count["infeasible"],
                          count["unknown"], len(reached & feasible), len(reached - feasible))


def run_heading_maps(scenario: Scenario, spec: MapSpec, n_headings: int, out: str | Path | None = None,
                     executor: Executor | None = None,
                     on_map: Callable[[int, HeadingSummary], None] | None = None,
                     reference_out: str | Path | None = None) -> HeadingMaps:
    """The method's map and the vehicle reference's map at each of ``n_headings`` headings (resumed from
    ``out`` where given); ``on_map(k, summary)`` after each heading. The reference maps are kept in
    ``reference_out`` (default ``out/vehicle``), which several methods' runs can share."""
    headings = grid_headings(n_headings)
    if spec.heading is not None:
        raise NogoError(f"a map over headings sets each start heading itself: leave heading out (got "
                        f"{spec.heading!r})")
    maps, references, summaries = [], [], []
    for k, h in enumerate(headings):
        one = dataclasses.replace(spec, heading=float(h))
        result = run_map(scenario, one, None if out is None else heading_folder(out, k), executor)
        if spec.method == REFERENCE:
            reference = result
        else:
            ref_spec = MapSpec(REFERENCE, spec.extent, spec.spacing, float(h), options=REFERENCE_OPTIONS,
                               center=spec.center)
            reference = run_map(scenario, ref_spec, reference_folder(out, k, reference_out), executor)
        maps.append(result)
        references.append(reference)
        summaries.append(summarise(h, result, reference))
        if on_map is not None:
            on_map(k, summaries[-1])
    return HeadingMaps(spec, headings, maps, references, summaries)


def heading_folder(out: str | Path, k: int) -> Path:
    """The folder of heading ``k``'s map."""
    return Path(out) / f"heading_{k:02d}"


def reference_folder(out: str | Path | None, k: int, reference_out: str | Path | None = None) -> Path | None:
    """The folder of the vehicle reference's map at heading ``k`` (None: not kept)."""
    if reference_out is not None:
        return heading_folder(reference_out, k)
    return None if out is None else heading_folder(Path(out) / REFERENCE_FOLDER, k)


def write_summary(maps: HeadingMaps, path: str | Path) -> Path:
    """``headings.csv``: one line per heading (degrees and radians) and a total line."""
    path = Path(path)
    lines = ["heading_deg,heading,starts,reached,feasible,infeasible,unknown,reached_feasible,share,beyond"]
    for s in maps.summaries:
        lines.append(f"{math.degrees(s.heading):.3f},{s.heading:.12g},{s.starts},{s.reached},{s.feasible},"
                     f"{s.infeasible},{s.unknown},{s.reached_feasible},{s.share:.6f},{s.beyond}")
    total = [sum(getattr(s, f) for s in maps.summaries) for f in
             ("starts", "reached", "feasible", "infeasible", "unknown", "reached_feasible")]
    lines.append(f"all,,{','.join(map(str, total))},{maps.share:.6f},{sum(s.beyond for s in maps.summaries)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


__all__ = [
    "MAX_HEADINGS", "REFERENCE", "HeadingMaps", "HeadingSummary", "grid_headings", "heading_folder",
    "reference_folder", "run_heading_maps", "summarise", "write_summary"
]
