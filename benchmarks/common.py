"""What the benchmarks share: the map grid, timing, scenario lookup, and the one way a benchmark reports its
numbers (a ``BENCH-RESULT`` line of JSON that ``benchmarks/run.py`` collects)."""

from __future__ import annotations

import json
import platform
import statistics
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from nogo.maps.runner import grid_starts
from nogo.report.timing import interleaved_medians
from nogo.scenario import Scenario, builtin_names, builtin_scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]
RESULT_TAG = "BENCH-RESULT "
"""The prefix of the line a benchmark prints its numbers on (one JSON object)."""


def grid(s: Scenario | None = None, spacing: float = 20.0, extent: float = 500.0) -> np.ndarray:
    """The map grid's starts outside every zone (the paper's: 51 x 51 over [-500, 500]^2 at spacing 20)."""
    s = s or Scenario()
    return grid_starts(s, extent, spacing)[1]


def scenario(name: str) -> Scenario:
    """A built-in scenario by name, or a scenario file."""
    return builtin_scenario(name) if name in builtin_names() else load_scenario(name)


def median_seconds(fn: Callable[[], Any], repeats: int = 7, number: int = 1) -> float:
    """Median over ``repeats`` rounds of the mean wall time of ``number`` calls of ``fn``, after one untimed
    call (builds, JITs)."""
    fn()
    rounds = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        rounds.append((time.perf_counter() - t0) / number)
    return statistics.median(rounds)


def spread(values) -> dict[str, float]:
    """Median, minimum and maximum of ``values`` (the spread over seeds or rounds)."""
    v = [float(x) for x in values]
    return {"median": statistics.median(v), "min": min(v), "max": max(v)}


def machine() -> str:
    """One line on the machine a number was measured on."""
    return f"{platform.machine()}, {_cores()} cores, Python {platform.python_version()}"


def commit() -> str:
    """The short commit of the working tree (with ``+`` where it has changes)."""
    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
        return sha + ("+" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def report(**numbers: Any) -> None:
    """Print this benchmark's numbers as one ``BENCH-RESULT`` line for the suite runner."""
    print(RESULT_TAG + json.dumps(numbers, default=float), flush=True)


def _cores() -> int:
    import os
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


__all__ = ["RESULT_TAG", "ROOT", "commit", "grid", "interleaved_medians", "machine", "median_seconds", "report",
           "scenario", "spread"]
