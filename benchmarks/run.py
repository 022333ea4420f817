"""The benchmark suite: every benchmark of :data:`SUITE`, each in its own process, its numbers saved as JSON in
``benchmarks/results/`` and BENCHMARKS.md written from them (one row per benchmark).

Run: .venv/bin/python -m benchmarks.run [--quick] [--only NAME ...] [--timeout SECONDS]
(``make bench``, ``make bench-quick``). ``--quick`` runs the small size of each, as CI-like runs do; a
benchmark not run keeps its last saved result.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from benchmarks.common import RESULT_TAG, ROOT, commit, machine

RESULTS = ROOT / "benchmarks" / "results"
AGENTS = {"general_agent": ROOT / "results" / "agents" / "general.zip",
          "specialised_agent": ROOT / "results" / "agents" / "specialised.zip"}
"""The agents a benchmark may plan with: the ones ``make demo`` trains (``{general_agent}`` in its arguments)."""


@dataclass(frozen=True)
class Benchmark:
    """One row of BENCHMARKS.md."""

    name: str
    module: str
    full: tuple[str, ...]
    """Its arguments at full size."""
    quick: tuple[str, ...]
    """... at the quick size (CI-like runs)."""
    measures: str
    target: str
    value: str
    """How its numbers read in the table: a format string over the numbers it reports."""
    quick_value: str | None = None
    """... at the quick size, where it reports other numbers (None: ``value``)."""

    def arguments(self, quick: bool) -> list[str]:
        """Its arguments, the agents it names as paths from the repository's root."""
        files = {k: str(v.relative_to(ROOT)) for k, v in AGENTS.items()}
        return [a.format(**files) for a in (self.quick if quick else self.full)]

    def command(self, quick: bool) -> list[str]:
        return [sys.executable, "-m", self.module, *self.arguments(quick)]

    def needs(self) -> list[Path]:
        """The agent files its arguments name."""
        return [p for k, p in AGENTS.items() if any("{" + k + "}" in a for a in self.full + self.quick)]


SUITE = [
    Benchmark("exact", "benchmarks.exact.bench_exact", (), (),
              "exact planner: one path with nogo.plan (one zone, five zones), the 51 x 51 grid vectorised",
              "one path <= 1 ms, the grid <= 50 ms",
              "{one_path_ms:.3f} ms a path, five zones {five_zones_ms:.2f} ms; grid {grid_ms:.2f} ms"),
    Benchmark("exact-bounds", "benchmarks.exact.bench_bounds", ("--layouts", "60"), ("--layouts", "8"),
              "bounds across a zone: the exact planner against PS on random layouts (seed 21)",
              "PS never below exact, worst gap <= 0.1 %",
              "bounds change {changed_share:.0%} of optima; PS solved {ps_solved_share:.0%}, below exact "
              "{ps_below}, worst gap {ps_worst_gap:.4%}"),
    Benchmark("zones", "benchmarks.exact.bench_zones", (), ("--zones", "1", "10", "50"),
              "time and peak memory of one path of every planner kind against the zones (1 to 1,000)",
              "200 zones: exact <= 2 s, pursuit and ddpg <= 1 s, step optimum and PS <= 30 s, peak <= 2 GB; "
              "1,000: within 5x or refused in < 1 s",
              "200 zones: exact {exact[zones_200][seconds]:.2f} s, pursuit {pursuit[zones_200][seconds]:.2f} s, "
              "ddpg {ddpg[zones_200][seconds]:.2f} s, step optimum {step_optimum[zones_200][seconds]:.1f} s, "
              "PS {ps[zones_200][seconds]:.1f} s; 1,000: exact {exact[zones_1000][seconds]:.1f} s, pursuit "
              "{pursuit[zones_1000][seconds]:.1f} s, PS {ps[zones_1000][reason]} in "
              "{ps[zones_1000][seconds]:.3f} s; peak {worst_peak_gb:.2f} GB",
              "{largest} zones: exact {exact[zones_50][seconds]:.2f} s, pursuit {pursuit[zones_50][seconds]:.2f} s, "
              "step optimum {step_optimum[zones_50][seconds]:.1f} s, PS {ps[zones_50][seconds]:.1f} s; "
              "peak {worst_peak_gb:.2f} GB"),
    Benchmark("ps", "benchmarks.ps.bench_ps", (), ("--grid-spacing", "100", "--repeats", "5"),
              "PS on the paper case (exact guess, fixed speed) and over the paper's grid",
              "paper case <= 50 ms and 11 iterations; grid 100 %, worst gap <= 0.5 %",
              "paper {paper[fixed_exact][median_ms]:.1f} ms, {paper[fixed_exact][iterations]} iterations, gap "
              "{paper[fixed_exact][gap]:.4%}; grid {grid[fixed][success]:.1%}, worst gap {grid[fixed][worst_gap]:.4%}"),
    Benchmark("ps-oracle", "benchmarks.ps.bench_oracle", (), ("--spacing", "100", "--layouts", "10", "--starts", "4"),
              "PS without the exact planner (grid guess) against PS with it, every built-in and held-out layouts",
              ">= 99.9 % solved, >= 99 % within 0.1 %, median <= 3x PS's with it, p99 <= 1 s",
              "worst set: solved {worst[solved]:.2%}, within 0.1 % {worst[within]:.2%}, median "
              "{worst[median_ratio]:.1f}x PS's with it, p99 {worst[p99_ms]:.0f} ms"),
    Benchmark("ps-pinned", "benchmarks.ps.bench_pinned", (),
              ("--scenarios", "paper", "--starts", "2", "--headings", "4"),
              "PS with the start heading pinned: random starts x headings on three built-ins",
              "every pair solved with 6 refinements", "solved {solved_6:.1%} (3 refinements: {solved_3:.1%})"),
    Benchmark("ps-plan-guess", "benchmarks.ps.bench_plan_guess", (), ("--scenarios", "three_zones", "--starts", "6"),
              "PS from a pursuit rollout as its guess, both vehicles, on the multi-zone built-ins",
              "100 % solved, worst gap <= 0.1 %", "solved {solved_share:.1%}, worst gap {worst_gap:.2e}"),
    Benchmark("ps-scenarios", "benchmarks.ps.bench_scenarios", (), ("--spacing", "100"),
              "PS against the exact planner over every built-in's grid (exact helper on)",
              "PS reaches 100 % of exact's starts, gap <= 0.1 %",
              "PS reaches {ps_of_exact:.2%} of exact's starts, worst gap {worst_gap:.2e}"),
    Benchmark("ps-turn-limited", "benchmarks.ps.bench_turn_limited", (), ("--poses", "10"),
              "turn-limited PS against the turn-limited exact planner on random poses",
              "worst gap <= 0.05 %, no failure",
              "worst gap {worst_gap:.2e}, {ps_failed} failed; paper case {paper_ms:.1f} ms"),
    Benchmark("ps-agent-guess", "benchmarks.ps.bench_agent_ps", ("{general_agent}",),
              ("{general_agent}", "--spacing", "100"),
              "ddpg+ps against PS from the exact and the straight guess over the paper's grid",
              "100 % solved within 0.1 %",
              "agent's guess: solved {agent[solved]:.1%}, worst gap {agent[worst_gap]:.4%}, median "
              "{agent[median_ms]:.1f} ms; straight guess solved {straight[solved]:.1%}"),
    Benchmark("solvers", "benchmarks.solvers.bench_solvers", (), ("--spacing", "500"),
              "NLP solvers side by side behind PS (IPOPT, arc search, line search), exact and straight guess",
              "arc search solves what IPOPT solves, fewer iterations",
              "exact guess: IPOPT {exact[ipopt][median_iterations]:.0f} / arc {exact[arcsearch][median_iterations]:.0f}"
              " median iterations, {exact[ipopt][median_ms]:.1f} / {exact[arcsearch][median_ms]:.1f} ms"),
    Benchmark("solvers-regularisation", "benchmarks.solvers.bench_regularisation", (), ("--spacing", "250"),
              "the constraint regularisation at every iteration against IPOPT's own rule",
              "fewer iterations, the same answers",
              "median iterations {nogo[median_iterations]:.0f} against {ipopt[median_iterations]:.0f}"),
    Benchmark("agents", "benchmarks.agents.bench_rl", ("--seeds", "0", "1", "2"), ("--seeds", "0", "--skip-general"),
              "the specialised agent's two stages over seeds; a general agent's inference speed",
              "the proven optimum, 21 steps, on every seed",
              "steps {specialised_steps[median]:.0f} ({specialised_steps[min]:.0f}-{specialised_steps[max]:.0f}), "
              "training {specialised_seconds[median]:.0f} s ({specialised_seconds[min]:.0f}-"
              "{specialised_seconds[max]:.0f})"),
    Benchmark("agents-zones", "benchmarks.agents.bench_general_zones", (),
              ("--budget", "2000", "--scenarios", "three_zones"),
              "general agents on the multi-zone built-ins against the step vehicle's feasible starts",
              ">= 99 % of the vehicle's feasible starts", "worst built-in {worst_share:.2%}"),
    Benchmark("agents-specialised", "benchmarks.agents.bench_specialised", (),
              ("--builtins", "paper", "--layouts", "1", "--seeds", "0"),
              "the specialised preset (both stages) on every built-in and 10 held-out random layouts, 5 seeds each",
              "every run reaches the goal in <= the proven fewest steps + 1, training <= 3 min",
              "{met_share:.0%} of {runs} runs met it (reached {reached_share:.0%}); worst +{worst_over} steps; "
              "slowest {slowest_seconds:.0f} s"),
    Benchmark("agents-any-layout", "benchmarks.agents.bench_any_layout", ("--layout-seed", "1"),
              ("--seeds", "0", "--budget", "20000", "--layouts", "2", "--builtin-spacing", "100", "--ps-layouts",
               "1", "--ps-spacing", "250"),
              "any-layout agents (seeds 0, 1) on 100 held-out random layouts of seed 1 (never looked at in "
              "tuning; spacing 50) and every built-in (spacing 20), one path, ddpg+ps from them",
              ">= 99 % of the vehicle-feasible starts, worst decile >= 97 %, built-ins >= 99 %, steps <= fewest + 1, "
              "training <= 20 min, one path <= 0.3 ms, ddpg+ps 100 % within 0.1 %",
              "held-out {share[median]:.2%} (worst decile {worst_decile[median]:.2%}), built-ins worst "
              "{builtin_worst[median]:.2%}, steps +{steps_over[median]:.0f}, training {train_seconds[median]:.0f} s, "
              "one path {one_path_ms[median]:.3f} ms, ddpg+ps (exact helper) {combined_share:.2%} (worst gap "
              "{combined_worst_gap:.2e}), without it {combined_no_oracle_share:.2%} ({combined_no_oracle_within:.2%} "
              "within 0.1 %); pursuit {pursuit_share[median]:.2%}"),
    Benchmark("moving-reference", "benchmarks.moving.bench_reference", (), ("--threats", "10"),
              "the full-information reference (PS, time-varying constraints) on the moving built-ins and 200 "
              "held-out random threat scenarios of seed 1, verified against the zones' motion",
              "100 % of the built-ins, >= 99 % of the random scenarios",
              "built-ins {builtins[solved]:.0%}, random {random[solved]:.2%} (motion matters on "
              "{random[motion_matters]:.0%}); over the lower bound median {random[bound_gap_median]:.2%}, max "
              "{random[bound_gap_max]:.1%}; {random[median_s]:.2f} s a solve (p99 {random[p99_s]:.1f} s)"),
    Benchmark("moving-closed-loop", "benchmarks.moving.bench_closed_loop",
              ("--agent", "results/agents/any_layout.zip"), ("--threats", "10"),
              "every planner in closed loop on 500 held-out random threat scenarios of seed 1, against the 0.25 s "
              "period, beside the full-information optimum (the any-layout agent is trained first if missing)",
              "best >= 99 % of those the optimum reaches, arrival within 5 % (median); PS p99 <= 250 ms, misses "
              "<= 0.1 %; agents <= 0.3 ms",
              "best {best} {best_success:.1%} (arrival {best_gap:+.2%}); exact {exact[success]:.1%}, pursuit "
              "{pursuit[success]:.1%}, PS {ps[success]:.1%} (p99 {ps[p99_ms]:.0f} ms, misses {ps[miss_share]:.2%}; "
              "without the clock {ps_without_the_clock[success]:.1%}), ddpg {ddpg[success]:.1%} "
              "({ddpg[median_ms]:.3f} ms), ddpg+ps {ddpg_ps[success]:.1%} (p99 {ddpg_ps[p99_ms]:.0f} ms, misses "
              "{ddpg_ps[miss_share]:.2%})",
              "best {best} {best_success:.1%} (arrival {best_gap:+.2%}); exact {exact[success]:.1%}, pursuit "
              "{pursuit[success]:.1%}, PS {ps[success]:.1%} (p99 {ps[p99_ms]:.0f} ms, misses {ps[miss_share]:.2%})"),
    Benchmark("agents-headings", "benchmarks.agents.bench_headings", ("--shares", "1.0", "--seeds", "0", "1", "2"),
              ("--shares", "1.0", "--budget", "2000", "--headings", "2"),
              "general agents from random start headings over the grid x 16 headings",
              ">= 99 % of the vehicle-feasible (start, heading) pairs",
              "all pairs {share_1_critic_0[median]:.2%} ({share_1_critic_0[min]:.2%}-{share_1_critic_0[max]:.2%})"),
    Benchmark("agents-checkpoints", "benchmarks.agents.bench_checkpoints", (),
              ("--budget", "2000", "--headings", "2", "--eval-starts", "64"),
              "what each checkpoint of a heading-general training reaches",
              "the kept policy among the best checkpoints",
              "{checkpoints} checkpoints; the last: actor {final_actor_pairs:.2%}, critic search "
              "{final_critic_pairs:.2%} of the pairs"),
    Benchmark("step-optimum", "benchmarks.step_optimum.bench_vehicle", ("--workers", "2"), ("--random", "5"),
              "the step vehicle's optimum over the paper's grid (quick: random layouts)",
              "no start unknown, the optimum proven for every feasible start",
              "{goal[unknown]} unknown, optimum proven for {goal[optimal_share]:.1%}, {goal[seconds]:.0f} s",
              "{layouts} random layouts: {unknown} unknown, optimum proven for {proven_share:.0%}, {seconds:.0f} s"),
    Benchmark("one-path", "benchmarks.speed.bench_one_path", ("{specialised_agent}",),
              ("{specialised_agent}", "--repeats", "20", "--rounds", "2"),
              "one path at a time from the paper's start: the agent's rollout against PS, interleaved rounds",
              "PS / rollout >= 100 (the paper: 'hundreds')",
              "rollout {critic_0[rollout_ms]:.3f} ms; PS / rollout {critic_0[ps_over_rollout]:.0f}, "
              "PS / nogo.plan {critic_0[ps_over_plan]:.0f}"),
    Benchmark("maps", "benchmarks.speed.bench_maps", (), ("--skip-reproduce",),
              "whole-grid maps per method (51 x 51) and the quick reproduction",
              "exact <= 0.05 s, DDPG <= 0.5 s, PS <= 3 min on 2 cores",
              "exact {exact:.2f} s, pursuit {pursuit:.2f} s, ddpg {ddpg:.2f} s, PS {ps_fixed_speed:.0f} s"),
]
"""Every benchmark, in the table's order."""


def run(b: Benchmark, quick: bool, timeout: float) -> dict:
    """Run one benchmark in its own process; its saved result (the numbers, or why there are none)."""
    missing = [str(p.relative_to(ROOT)) for p in b.needs() if not p.is_file()]
    if missing:
        return {"status": f"skipped: needs {', '.join(missing)} (make demo trains it)"}
    t0 = time.perf_counter()
    proc = subprocess.Popen(b.command(quick), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)))
    timer = threading.Timer(timeout, proc.kill)
    timer.start()
    err: list[str] = []
    drain = threading.Thread(target=lambda: err.extend(proc.stderr), daemon=True)
    drain.start()
    lines = []
    try:
        for line in proc.stdout:
            if line.startswith(RESULT_TAG):
                lines.append(line)
            else:
                print("    " + line.rstrip(), flush=True)
        proc.wait()
    finally:
        timer.cancel()
        if proc.poll() is None:
            proc.kill()
    drain.join(5)
    if time.perf_counter() - t0 >= timeout:
        return {"status": f"timed out after {timeout:.0f} s"}
    if proc.returncode != 0 or not lines:
        last = "".join(err).strip().splitlines()[-1:] or [""]
        return {"status": f"failed (exit {proc.returncode}): {last}"[:300]}
    return {"status": "ok", "numbers": json.loads(lines[-1][len(RESULT_TAG):]),
            "seconds": time.perf_counter() - t0}


WORSE = 0.20
"""How much worse than the last saved run of the same size a number may get before the run names it."""
HIGHER_IS_BETTER = ("success", "solved", "share", "proven", "reached", "pairs")
"""Numbers whose name holds one of these are better higher (shares) unless it also holds one of
:data:`LOWER_IS_BETTER`; a ratio of two planners' times (``_over_``) is a measurement, neither; every other is
better lower (iterations, gaps, times, failures)."""
LOWER_IS_BETTER = ("miss", "fail")
"""Shares of something that went wrong (``miss_share``)."""
ROUNDING = 1e-6
"""A number that got worse by less than this is unchanged: a gap of a millionth, a microsecond."""


def leaves(numbers, prefix: str = "") -> dict[str, float]:
    """The numeric leaves of a result's numbers, by their dotted path."""
    if isinstance(numbers, dict):
        out = {}
        for k, v in numbers.items():
            out.update(leaves(v, f"{prefix}{k}."))
        return out
    if isinstance(numbers, (int, float)) and not isinstance(numbers, bool):
        return {prefix.rstrip("."): float(numbers)}
    return {}


def regressions(old: dict, new: dict, worse: float = WORSE) -> list[str]:
    """Every number of ``new`` more than ``worse`` worse than in ``old`` (both results of one size)."""
    if old.get("status") != "ok" or new.get("status") != "ok" or old.get("size") != new.get("size"):
        return []
    before, after = leaves(old["numbers"]), leaves(new["numbers"])
    out = []
    for name, b in before.items():
        a = after.get(name)
        if a is None or b != b or a != a or "_over_" in name:
            continue
        higher = any(word in name for word in HIGHER_IS_BETTER) and not any(w in name for w in LOWER_IS_BETTER)
        if (higher and a < b * (1 - worse)) or (not higher and a > b * (1 + worse) and a - b > ROUNDING):
            out.append(f"{name}: {b:.4g} -> {a:.4g}")
    return out


def value(b: Benchmark, result: dict) -> str:
    if result.get("status") != "ok":
        return result.get("status", "not run")
    try:
        form = b.quick_value if result.get("size") == "quick" and b.quick_value else b.value
        return form.format(**result["numbers"])
    except (KeyError, IndexError, ValueError, TypeError) as exc:
        return f"(numbers without {exc})"


def table(results: dict[str, dict]) -> str:
    """BENCHMARKS.md: one row per benchmark, from the saved results."""
    lines = ["# Benchmarks", "",
             "Written by `make bench` (`python -m benchmarks.run`) from `benchmarks/results/*.json`; each row the "
             "latest run of that benchmark. Timings are of a shared machine: compare ratios measured in one run.", "",
             "| benchmark | command | measures | target | latest value | size | machine | commit |",
             "|---|---|---|---|---|---|---|---|"]
    for b in SUITE:
        r = results.get(b.name, {})
        size = r.get("size", "-")
        command = " ".join(["python -m", b.module, *b.arguments(size == "quick")])
        cells = [b.name, f"`{command}`", b.measures, b.target, value(b, r), size, r.get("machine", "-"),
                 r.get("commit", "-")]
        lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def saved() -> dict[str, dict]:
    out = {}
    for path in RESULTS.glob("*.json"):
        try:
            out[path.stem] = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError):
            continue
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the small size of each benchmark")
    ap.add_argument("--only", nargs="+", metavar="NAME", choices=[b.name for b in SUITE])
    ap.add_argument("--timeout", type=float, default=3600.0, help="seconds a benchmark may run")
    ap.add_argument("--table-only", action="store_true", help="write BENCHMARKS.md from the saved results")
    args = ap.parse_args()
    RESULTS.mkdir(exist_ok=True)
    if not args.table_only:
        for b in SUITE:
            if args.only and b.name not in args.only:
                continue
            print(f"{b.name} ...", flush=True)
            result = run(b, args.quick, args.timeout)
            result.update(size="quick" if args.quick else "full", machine=machine(), commit=commit())
            if result["status"].startswith("skipped") and (RESULTS / f"{b.name}.json").is_file():
                print(f"  {result['status']}; the last result kept")
                continue
            path = RESULTS / f"{b.name}.json"
            before = json.loads(path.read_text()) if path.is_file() else {}
            path.write_text(json.dumps(result, indent=1) + "\n")
            print(f"  {value(b, result)}", flush=True)
            for line in regressions(before, result):
                print(f"  worse than the last run ({before.get('commit', '?')}) by more than {WORSE:.0%}: {line}")
    (ROOT / "BENCHMARKS.md").write_text(table(saved()))
    print(f"written {ROOT / 'BENCHMARKS.md'}")


if __name__ == "__main__":
    main()
