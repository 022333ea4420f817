"""Time and peak memory of the planners against the number of zones: one path across a box of many small zones
(radius 5-25, seeded), each case in a process of its own so that its peak memory is its own.

Targets at 200 zones: exact <= 2 s, pursuit and an agent <= 1 s a path, the step optimum and PS <= 30 s, peak
memory <= 2 GB; at 1,000 zones within 5x those or refused (each method's limit, ``Method.max_zones``) in under
a second. The agent (ddpg) is trained briefly in its case's process; only its rollout is timed.

Run: .venv/bin/python -m benchmarks.exact.bench_zones [--zones 1 10 50 200 1000] [--methods exact pursuit ...]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

from benchmarks.common import report

CASE = """
import json, resource, sys, time
import numpy as np
import nogo
from nogo.scenario import Scenario, Zone
n, method = int(sys.argv[1]), sys.argv[2]
rng = np.random.default_rng(0)
zones = []
while len(zones) < n:
    c, r = rng.uniform(-550, 550, 2), rng.uniform(5, 25)
    if np.hypot(*(c - [500, 500])) > r + 60 and np.hypot(*(c - [-500, -500])) > r + 60:
        zones.append(Zone((float(c[0]), float(c[1])), float(r)))
s = Scenario(zones=tuple(zones), start=(500.0, 500.0), goal=(-500.0, -500.0), turn_radius=4.0, max_steps=100)
options = {"vehicle": "turn-limited"} if method == "turn-limited" else {}
if method == "ddpg" and n <= nogo.planners.METHODS["ddpg"].max_zones:
    import tempfile
    from nogo.rl.config import new_agent_config
    from nogo.rl.train import train
    cfg = new_agent_config("specialised", s, budget_steps=300, learning_starts=100, eval_every=300, buffer_size=2000)
    options = {"agent": train(s, cfg, tempfile.mkdtemp() + "/a.zip")}
t0 = time.perf_counter()
try:
    reason = nogo.plan(s, "exact" if method == "turn-limited" else method, **options).reason
except nogo.NogoError:
    reason = "refused"
print(json.dumps({"seconds": time.perf_counter() - t0, "reason": reason,
                  "peak_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--zones", type=int, nargs="+", default=[1, 10, 50, 200, 1000])
    ap.add_argument("--methods", nargs="+", default=["exact", "turn-limited", "pursuit", "step-optimum", "ps", "ddpg"])
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds a case may run")
    args = ap.parse_args()
    print(f"{'method':14} {'zones':>6} {'seconds':>8} {'peak GB':>8}  reason")
    numbers: dict[str, dict[str, dict]] = {}
    for method in args.methods:
        for n in args.zones:
            try:
                r = subprocess.run([sys.executable, "-c", CASE, str(n), method], capture_output=True, text=True,
                                   timeout=args.timeout)
                out = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else \
                    {"seconds": None, "peak_gb": None, "reason": f"exit {r.returncode}"}
            except subprocess.TimeoutExpired:
                out = {"seconds": None, "peak_gb": None, "reason": f"over {args.timeout:.0f} s"}
            numbers.setdefault(method.replace("-", "_"), {})[f"zones_{n}"] = out
            sec = "-" if out["seconds"] is None else f"{out['seconds']:8.2f}"
            mem = "-" if out["peak_gb"] is None else f"{out['peak_gb']:8.2f}"
            print(f"{method:14} {n:6d} {sec:>8} {mem:>8}  {out['reason']}", flush=True)
    largest = f"zones_{max(args.zones)}"
    report(largest=max(args.zones), **numbers,
           worst_peak_gb=max((v[largest]["peak_gb"] or 0.0) for v in numbers.values()))


if __name__ == "__main__":
    main()
