"""General agents trained over random start headings, mapped over the grid x N headings
against the step vehicle's feasible set at each heading.

For each share of random headings in training (``--shares``; 0 is the paper's rule, heading at the goal) and
each seed, a general agent is trained as ``nogo reproduce --quick`` trains one (the GENERAL preset, 80,000
steps) with ``random_headings`` = that share, then mapped over the 51 x 51 grid at N headings (``nogo map
--headings N``); the vehicle's maps (classes only) are computed once and shared. Also the map with the
heading at the goal (the paper's rule), against the vehicle's feasible set there.

Prints per agent and critic search (``AgentConfig.critic_search``; 0: the actor alone): training seconds, the
share of the vehicle-feasible (start, heading) pairs reached, the
worst heading's share, the share at the goal heading; then the share per heading.
Usage: .venv/bin/python -m benchmarks.agents.bench_headings [--scenario paper] [--shares 0 0.5 1] [--seeds 0]
       [--headings 16] [--budget 80000] [--observation zones] [--action-search 9] [--set FIELD=VALUE ...]
       (a VALUE of whole numbers separated by commas is a tuple: --set net_arch=128,128)
       [--critic-search 0 9] [--out /tmp/nogo_headings]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks.common import report, spread
from nogo.maps.headings import grid_headings, run_heading_maps
from nogo.maps.runner import MapSpec, run_map
from nogo.rl.config import new_agent_config
from nogo.rl.train import train
from nogo.scenario import builtin_scenario, load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--shares", type=float, nargs="+", default=[0.0, 0.5, 1.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--headings", type=int, default=16)
    ap.add_argument("--budget", type=int, default=80_000)
    ap.add_argument("--observation", default=None, help="the agents' observation layout (default: the preset's)")
    ap.add_argument("--action-search", type=int, default=None, help="the agents' action search (default: the "
                    "preset's)")
    ap.add_argument("--set", nargs="+", default=[], metavar="FIELD=VALUE",
                    help="other TrainConfig fields for every agent, e.g. retry_failures=0.3")
    ap.add_argument("--critic-search", type=int, nargs="+", default=[0],
                    help="map each agent planning with these critic searches (0: the actor alone)")
    ap.add_argument("--out", default="/tmp/nogo_headings")
    args = ap.parse_args()
    torch.set_num_threads(1)
    extra = parse_set(args.set)
    s = load_scenario(args.scenario) if args.scenario.endswith(".toml") else builtin_scenario(args.scenario)
    out = Path(args.out) / s.name
    t0 = time.perf_counter()
    vehicle, at_goal = vehicle_maps(s, args.headings, out)
    print(f"vehicle maps: {args.headings} headings + the goal rule, {time.perf_counter() - t0:.0f} s; feasible "
          f"{vehicle.feasible} of {sum(m.starts for m in vehicle.summaries)} (start, heading) pairs, unknown "
          f"{sum(m.unknown for m in vehicle.summaries)}", flush=True)
    goal_feasible = {(r.ix, r.iy) for r in at_goal.rows if r.class_ == "feasible"}
    print(f"{'share':>5} {'seed':>4} {'critic':>6} {'train s':>7} {'all pairs':>9} {'worst':>7} {'at goal':>7}")
    per_heading, overall = {}, {}
    for share in args.shares:
        for seed in args.seeds:
            tag = (f"rh{share:g}_seed{seed}" + ("" if args.observation is None else f"_{args.observation}")
                   + ("" if args.action_search is None else f"_as{args.action_search}")
                   + "".join(f"_{k}{_tag(v)}" for k, v in extra.items()))
            changes = {k: v for k, v in (("observation", args.observation), ("action_search", args.action_search))
                       if v is not None} | extra
            path = out / f"general_{tag}.zip"
            t0 = time.perf_counter()
            if not path.is_file():
                train(s, new_agent_config("general", s, budget_steps=args.budget, seed=seed, random_headings=share,
                                         **changes), path)
            seconds = time.perf_counter() - t0
            for k in args.critic_search:
                spec = MapSpec("ddpg", options={"agent": str(path)} | ({"critic_search": k} if k else {}))
                maps = run_heading_maps(s, spec, args.headings, out / (f"map_{tag}" + (f"_cs{k}" if k else "")),
                                        reference_out=out / "vehicle")
                goal = run_map(s, spec)
                reached = {(r.ix, r.iy) for r in goal.rows if r.success}
                shares = [m.share for m in maps.summaries]
                per_heading[(share, seed, k)] = shares
                overall[(share, seed, k)] = maps.share
                print(f"{share:5.2f} {seed:4d} {k:6d} {seconds:7.0f} {maps.share * 100:8.2f}% "
                      f"{min(shares) * 100:6.2f}% {len(reached & goal_feasible) / len(goal_feasible) * 100:6.2f}%",
                      flush=True)
    print("\nshare of the vehicle-feasible starts reached, per start heading (degrees)")
    degrees = [f"{math.degrees(h):6.1f}" for h in grid_headings(args.headings)]
    print(f"{'share':>5} {'seed':>4} {'critic':>6} " + " ".join(degrees))
    for (share, seed, k), shares in per_heading.items():
        print(f"{share:5.2f} {seed:4d} {k:6d} " + " ".join(f"{v * 100:6.1f}" for v in shares))
    if len(args.seeds) > 1:
        for share in args.shares:
            for k in args.critic_search:
                v = np.array([overall[(share, seed, k)] for seed in args.seeds]) * 100
                print(f"share {share:g}, critic search {k}, over seeds {args.seeds}: all pairs {v.mean():.2f} % "
                      f"(min {v.min():.2f}, max {v.max():.2f})")
    report(**{f"share_{share:g}_critic_{k}": spread([overall[(share, seed, k)] for seed in args.seeds])
              for share in args.shares for k in args.critic_search})

def vehicle_maps(s, n_headings: int, out: Path):
    """The step vehicle's classes over the grid at ``n_headings`` headings (``out/vehicle``) and with the
    heading at the goal (``out/vehicle_goal``), computed once and reused from there."""
    spec = MapSpec("step-optimum", options={"classes_only": True})
    return run_heading_maps(s, spec, n_headings, out / "vehicle"), run_map(s, spec, out / "vehicle_goal")


def parse_set(items: list[str]) -> dict:
    """``--set FIELD=VALUE ...`` as TrainConfig changes."""
    return {key: _number_or_numbers(value) for key, _, value in (item.partition("=") for item in items)}


def _number_or_numbers(text: str):
    """A --set value: a number, or whole numbers separated by commas (a tuple, e.g. net_arch=128,128)."""
    if "," in text:
        return tuple(int(v) for v in text.split(","))
    return float(text) if "." in text or "e" in text else int(text)


def _tag(value) -> str:
    return "x".join(str(v) for v in value) if isinstance(value, tuple) else f"{value:g}"


if __name__ == "__main__":
    main()
