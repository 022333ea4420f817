"""The benchmark suite as data: every row names a script that exists and reports its numbers, and BENCHMARKS.md
is exactly the table ``make bench`` writes from the saved results (no narrative beside it)."""

import importlib.util
import json
from pathlib import Path

from benchmarks import run

ROOT = Path(__file__).resolve().parents[1]


def test_every_benchmark_names_a_script_that_reports():
    for b in run.SUITE:
        spec = importlib.util.find_spec(b.module)
        assert spec is not None and spec.origin, b.module
        assert "report(" in Path(spec.origin).read_text(), b.module
    assert len({b.name for b in run.SUITE}) == len(run.SUITE)


def test_benchmarks_md_is_the_table_of_the_saved_results():
    assert (ROOT / "BENCHMARKS.md").read_text() == run.table(run.saved())


def test_a_row_reads_its_numbers_or_says_why_there_are_none():
    b = next(b for b in run.SUITE if b.name == "exact")
    ok = {"status": "ok", "numbers": {"one_path_ms": 0.2, "five_zones_ms": 1.0, "grid_ms": 0.35}}
    assert run.value(b, ok) == "0.200 ms a path, five zones 1.00 ms; grid 0.35 ms"
    assert run.value(b, {"status": "timed out after 60 s"}) == "timed out after 60 s"
    assert "numbers without" in run.value(b, {"status": "ok", "numbers": {}})
    table = run.table({"exact": {**ok, "size": "quick", "machine": "m", "commit": "abc"}})
    assert len([line for line in table.splitlines() if line.startswith("| ")]) == len(run.SUITE) + 1
    assert "| exact | `python -m benchmarks.exact.bench_exact` |" in table and "| quick | m | abc |" in table


def test_saved_results_are_json_with_a_status():
    for path in (ROOT / "benchmarks" / "results").glob("*.json"):
        assert "status" in json.loads(path.read_text()), path


def test_a_number_that_got_worse_by_more_than_a_fifth_is_named():
    old = {"status": "ok", "size": "quick", "numbers": {"paper": {"iterations": 11, "median_ms": 10.0},
                                                         "grid": {"success": 1.0, "worst_gap": 1e-4}}}
    new = {"status": "ok", "size": "quick", "numbers": {"paper": {"iterations": 108, "median_ms": 11.0},
                                                         "grid": {"success": 0.7, "worst_gap": 1e-4}}}
    assert run.regressions(old, new) == ["paper.iterations: 11 -> 108", "grid.success: 1 -> 0.7"]
    assert run.regressions(new, old) == []
    assert run.regressions(old, {**new, "size": "full"}) == []


def test_a_share_of_misses_is_better_lower_and_rounding_is_no_regression():
    old = {"status": "ok", "size": "full", "numbers": {"ps": {"miss_share": 0.02, "gap": 1e-8, "reached": 0.9}}}
    new = {"status": "ok", "size": "full", "numbers": {"ps": {"miss_share": 0.0004, "gap": 2e-8, "reached": 0.9}}}
    assert run.regressions(old, new) == []
    assert run.regressions(new, old) == ["ps.miss_share: 0.0004 -> 0.02"]
