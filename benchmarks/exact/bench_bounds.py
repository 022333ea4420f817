"""Bounds that cut a zone: the exact planner (which keeps to them) against the PS planner (whose nodes keep to
them), on random layouts built so that the bounds often matter: a zone across the top side of a 1000 x 1000
box, start and goal near that side on either side of it, up to two more zones anywhere.

Run: .venv/bin/python -m benchmarks.exact.bench_bounds [--layouts 60] [--seed 21] [--vehicle free|turn-limited]
Prints how many layouts the bounds change the exact optimum on (against the same layout in the open plane),
how many the turn-limited exact path is not proven on (the plane's left the bounds), PS solved, PS below the
exact length (none expected where the exact length is proven), the worst PS gap, and the exact planner's
median time per path in the box and in the plane, side by side.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np

from benchmarks.common import report
from nogo.planners import plan
from nogo.scenario import Scenario, Zone
from nogo.shortest.visibility import cutting_bounds

BOX = ((-500.0, 500.0), (-500.0, 500.0))
PLANE = ((-5e3, 5e3), (-5e3, 5e3))


def layouts(rng: np.random.Generator, n: int, vehicle: str):
    """``n`` valid scenarios whose bounds cut a zone and whose goal the exact planner reaches."""
    smallest = 100.0 if vehicle == "turn-limited" else 60.0  # no zone tighter than the turn
    while n:
        cy = float(rng.uniform(330, 480))
        zones = (Zone((float(rng.uniform(-150, 150)), cy), float(rng.uniform(150, 260))),)
        zones += tuple(Zone(tuple(rng.uniform(-520, 520, 2)), float(rng.uniform(smallest, 160)))
                       for _ in range(rng.integers(0, 3)))
        heading = float(rng.uniform(-np.pi, np.pi)) if vehicle == "turn-limited" else None
        try:
            s = Scenario(start=(float(rng.uniform(-495, -300)), float(rng.uniform(cy - 60, 495))),
                         goal=(float(rng.uniform(300, 495)), float(rng.uniform(cy - 60, 495))), zones=zones,
                         bounds=BOX, start_heading=heading)
        except ValueError:
            continue
        if cutting_bounds(s) is None or not plan(s, "exact", vehicle=vehicle).success:
            continue
        n -= 1
        yield s


def timed(s: Scenario, vehicle: str, repeats: int = 20) -> tuple[float, object]:
    best = None
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        best = plan(s, "exact", vehicle=vehicle)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--layouts", type=int, default=60)
    ap.add_argument("--seed", type=int, default=21)
    ap.add_argument("--vehicle", choices=("free", "turn-limited"), default="free")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    changed = unproven = solved = below = 0
    worst = 0.0
    t_box, t_plane = [], []
    for s in layouts(rng, args.layouts, args.vehicle):
        tb, exact = timed(s, args.vehicle)
        tp, free = timed(dataclasses.replace(s, bounds=PLANE), args.vehicle)
        t_box.append(tb)
        t_plane.append(tp)
        changed += exact.length > free.length * (1 + 1e-9)
        unproven += not exact.details.get("exact", True)
        ps = plan(s, "ps", vehicle=args.vehicle)
        if ps.success:
            solved += 1
            gap = ps.length / exact.length - 1
            below += gap < -1e-6
            worst = max(worst, gap)
    n = args.layouts
    print(f"{n} layouts (seed {args.seed}), {args.vehicle} vehicle, a zone across the top of {BOX}")
    print(f"  bounds change the exact optimum on {changed} ({100 * changed / n:.0f} %); not proven on {unproven}")
    print(f"  PS solved {solved} / {n}; below the exact length on {below}; worst gap {100 * worst:.4f} %")
    print(f"  exact planner median per path: {1e3 * statistics.median(t_box):.3f} ms in the box, "
          f"{1e3 * statistics.median(t_plane):.3f} ms in the plane (ratio "
          f"{statistics.median(np.array(t_box) / np.array(t_plane)):.2f})")
    report(layouts=n, changed_share=changed / n, ps_solved_share=solved / n, ps_below=below, ps_worst_gap=worst,
           box_over_plane=statistics.median(np.array(t_box) / np.array(t_plane)))


if __name__ == "__main__":
    main()
