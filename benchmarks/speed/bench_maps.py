"""Whole-grid maps (51 x 51, spacing 20, the starts outside the zone) per method, and the quick reproduction.

Run: .venv/bin/python -m benchmarks.speed.bench_maps [--agent FILE.zip] [--skip-reproduce]
Targets: exact <= 0.05 s, DDPG <= 0.5 s, PS <= 3 min on 2 cores; `nogo reproduce --quick` ~10 min.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.common import report
from nogo.maps.executor import LocalExecutor
from nogo.maps.runner import MapSpec, run_map
from nogo.planners.agent import AgentPlanner
from nogo.rl.config import new_agent_config
from nogo.rl.train import train
from nogo.scenario import Scenario


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--agent", help="a trained agent (default: train one with the stage-1 defaults)")
    ap.add_argument("--skip-reproduce", action="store_true")
    args = ap.parse_args()
    s = Scenario()
    with tempfile.TemporaryDirectory() as d:
        agent = args.agent or str(train(s, new_agent_config("specialised"), Path(d) / "spec.zip").path)
        planner = AgentPlanner(agent=agent, steps=2 * s.max_steps)  # loaded once: the map time is the rollouts'
        rows = []
        for name, spec, executor in (
                ("exact", MapSpec("exact"), None),
                ("pursuit", MapSpec("pursuit"), None),
                ("ddpg (specialised agent, 48 steps)", MapSpec("ddpg", options={"agent": planner.agent}), None),
                ("ps fixed speed, 2 workers", MapSpec("ps", options={"speed": "fixed"}), LocalExecutor(2)),
                ("ps max speed, 2 workers", MapSpec("ps", options={"speed": "max"}), LocalExecutor(2))):
            t0 = time.perf_counter()
            r = run_map(s, spec, executor=executor)
            rows.append((name, len(r.rows), r.success_rate, time.perf_counter() - t0))
        print(f"{'map':40} {'starts':>6} {'success %':>9} {'seconds':>8}")
        for name, n, ok, sec in rows:
            print(f"{name:40} {n:6d} {ok * 100:9.1f} {sec:8.3f}")
        numbers = {name.split(" (")[0].split(",")[0].replace(" ", "_"): sec for name, _, _, sec in rows}
        if not args.skip_reproduce:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "nogo", "reproduce", "--quick", "--out", str(Path(d) / "r")],
                           check=True, stdout=subprocess.DEVNULL)
            print(f"\nnogo reproduce --quick (training included): {time.perf_counter() - t0:.0f} s")
            numbers["reproduce_quick"] = time.perf_counter() - t0
    report(**numbers)


if __name__ == "__main__":
    main()
