"""The full-information reference where zones move and appear: PS with time-varying path constraints on every
moving built-in and on random threat scenarios of the held-out stream. Per set: the share converged and verified
(the judge against the zones' motion, and dense sampling between the path's points), how far above the proven
lower bound (the static optimum without the moving zones), and the time a solve.

Targets: 100 % of the built-ins and >= 99 % of the random scenarios (each reachable: a witness path clears it).

Run: .venv/bin/python -m benchmarks.moving.bench_reference [--threats 200] [--seed 1]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from benchmarks.common import report
from nogo.layouts import HELD_OUT
from nogo.reference import full_information
from nogo.scenario import builtin_names, builtin_scenario
from nogo.threats import random_threats


def densely_clear(scenario, points, times, n: int = 20) -> bool:
    """The path sampled ``n`` times a segment, each sample against every zone where it is then."""
    s = np.linspace(0.0, 1.0, n)
    p = points[:-1, None] + s[None, :, None] * (points[1:] - points[:-1])[:, None]
    t = times[:-1, None] + s[None] * (times[1:] - times[:-1])[:, None]
    for z in scenario.zones:
        c = np.asarray(z.center) + t[..., None] * np.asarray(z.velocity)
        if ((np.linalg.norm(p - c, axis=-1) < z.radius - 1e-6) & (t >= z.appears_at)).any():
            return False
    return True


def measure(scenarios) -> dict:
    ok, gaps, seconds, moving = 0, [], [], 0
    for s in scenarios:
        t0 = time.perf_counter()
        ref = full_information(s, to="neighbourhood")
        seconds.append(time.perf_counter() - t0)
        good = ref.plan.success and densely_clear(s, ref.plan.points, ref.plan.times)
        ok += good
        if good:
            gaps.append(ref.bound_gap)
            moving += ref.bound_gap > 1e-6
        else:
            print(f"  not solved: {s.name}: {ref.plan.reason}", flush=True)
    gaps = np.array(gaps)
    return {"scenarios": len(scenarios), "solved": ok / max(len(scenarios), 1),
            "motion_matters": moving / max(ok, 1),
            "bound_gap_median": float(np.median(gaps)) if len(gaps) else float("nan"),
            "bound_gap_max": float(gaps.max()) if len(gaps) else float("nan"),
            "median_s": float(np.median(seconds)), "p99_s": float(np.percentile(seconds, 99))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threats", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    sets = {"builtins": [builtin_scenario(n) for n in builtin_names(moving=True)],
            "random": random_threats(args.threats, args.seed, HELD_OUT)}
    numbers = {}
    for name, scenarios in sets.items():
        m = measure(scenarios)
        numbers[name] = m
        print(f"{name:9} {m['scenarios']:4d} scenarios: solved {m['solved']:.2%}; motion matters on "
              f"{m['motion_matters']:.0%}; above the lower bound median {m['bound_gap_median']:.2%}, max "
              f"{m['bound_gap_max']:.2%}; {m['median_s']:.2f} s a solve (p99 {m['p99_s']:.2f} s)", flush=True)
    report(**numbers)


if __name__ == "__main__":
    main()
