"""The constraint regularisation at every iteration (``nogo.solvers.base.JACOBIAN_REGULARIZATION``) against
IPOPT's own rule (regularise only a matrix found singular, by 1e-8 mu^(1/4)), IPOPT behind the PS planner, in
one process: iterations, time per plan, solved starts, and how far t_f moves.

Run: .venv/bin/python -m benchmarks.solvers.bench_regularisation [--init exact|straight] [--vehicle free|turn-limited]
     [--spacing 100]
The grid (every start outside the zone, and the paper's start) is planned with IPOPT's rule, then with
nogo's; the NLP is rebuilt for each. "t_f vs IPOPT's rule": the largest relative change either way; "gap": the
largest relative gap to the exact optimum of the same vehicle.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import nogo.solvers.ipopt as ipopt
from benchmarks.common import report
from nogo.planners import plan
from nogo.planners.ps.planner import PSPlanner
from nogo.planners.ps.solve import nlp_solver
from nogo.scenario import Scenario

OURS = ("perturb_always_cd", "jacobian_regularization_value", "jacobian_regularization_exponent")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--init", choices=("exact", "straight"), default="exact")
    ap.add_argument("--vehicle", choices=("free", "turn-limited"), default="free")
    ap.add_argument("--spacing", type=float, default=100.0)
    args = ap.parse_args()
    s = Scenario()
    xs = np.arange(-500.0, 500.0 + args.spacing / 2, args.spacing)
    starts = np.array([(x, y) for x in xs for y in xs])
    starts = np.vstack([[s.start], starts[np.linalg.norm(starts, axis=1) > s.zones[0].radius]])
    best = np.array([plan(s.with_start(*p), "exact", vehicle=args.vehicle).travel_time for p in starts])
    ours = ipopt.ipopt_options
    rules = {"IPOPT's rule": lambda o: {k: v for k, v in ours(o).items() if k not in OURS}, "nogo's": ours}
    print(f"paper scenario, {len(starts)} starts (grid spacing {args.spacing:g} and the paper's), "
          f"init {args.init}, vehicle {args.vehicle}, IPOPT; one process")
    print(f"{'regularisation':15} {'solved':>7} {'med it':>6} {'mean it':>7} {'med ms':>7} {'mean ms':>7} "
          f"{'max gap':>9} {'t_f vs IPOPT rule':>22}")
    ref, numbers = None, {}
    for name, rule in rules.items():
        ipopt.ipopt_options = rule
        nlp_solver.cache_clear()
        planner = PSPlanner(init=args.init, vehicle=args.vehicle)
        plan(s, planner=planner)  # builds the NLP
        its, ms, tf = [], [], []
        for p in starts:
            t0 = time.perf_counter()
            result = plan(s.with_start(*p), planner=planner)
            ms.append((time.perf_counter() - t0) * 1e3)
            its.append(result.details.get("iterations", 0))
            tf.append(result.travel_time if result.success else np.nan)
        tf = np.array(tf)
        ref = tf if ref is None else ref
        with np.errstate(invalid="ignore"):
            moved = tf / ref - 1
            gap = np.nanmax(tf / best - 1)
        print(f"{name:15} {np.sum(~np.isnan(tf)):3d}/{len(tf):3d} {np.median(its):6.1f} {np.mean(its):7.1f} "
              f"{np.median(ms):7.1f} {np.mean(ms):7.1f} {100 * gap:8.4f}% "
              f"{np.nanmin(moved):+9.1e} .. {np.nanmax(moved):+8.1e}")
        numbers["nogo" if rule is ours else "ipopt"] = {"median_iterations": float(np.median(its)),
                                                        "mean_ms": float(np.mean(ms))}
    ipopt.ipopt_options = ours
    report(**numbers)


if __name__ == "__main__":
    main()
