"""What every evaluated checkpoint of one heading-general training reaches: the policy at each
evaluation (every ``eval_every`` steps), mapped like ``bench_headings.py`` maps the final agent, so that the
growth with training and the spread between neighbouring checkpoints show, and how well the training's own
evaluation (its 64 random starts, which choose the policy kept at the end) and a larger one predict them.

Per checkpoint: the training's evaluation (success, mean travel time), then by the actor alone and with the
critic search of ``--critic-search`` turns: the share of the vehicle-feasible (start, heading) pairs of the
grid x ``--headings`` headings, of the vehicle-feasible starts headed at the goal, and the success on
``--eval-starts`` random starts and headings (the training's own sampling, another seed). The agent's
rollouts are as long as its training episodes, as ``nogo map`` runs them.
Usage: .venv/bin/python -m benchmarks.agents.bench_checkpoints [--seed 0] [--budget 60000] [--headings 16]
       [--critic-search 9] [--eval-starts 1024] [--set FIELD=VALUE ...] [--out /tmp/nogo_headings]
       (the vehicle's maps are computed in --out, or reused from it: bench_headings.py's, the same)
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.logger import Logger

from benchmarks.agents.bench_headings import parse_set, vehicle_maps
from benchmarks.common import report
from nogo.maps.headings import grid_headings
from nogo.rl.config import HEADINGS_SETTINGS, new_agent_config
from nogo.rl.model import episode_length, make_env, make_model
from nogo.rl.policy import NumpyPolicy
from nogo.rl.rollout import rollout
from nogo.rl.train import EvalStop
from nogo.scenario import builtin_scenario
from nogo.vehicles.step import initial_headings, sample_headings, sample_starts


class KeepCheckpoints(EvalStop):
    """The training's own evaluation, keeping the policy (actor and critic) evaluated each time."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.kept: list[tuple[int, NumpyPolicy]] = []

    def _on_step(self) -> bool:
        before = len(self.history)
        go_on = super()._on_step()
        if len(self.history) > before:
            self.kept.append((self.num_timesteps, NumpyPolicy.from_sb3(self.model, self.config.observation, 2)))
        return go_on


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--budget", type=int, default=60_000)
    ap.add_argument("--headings", type=int, default=16)
    ap.add_argument("--critic-search", type=int, default=9)
    ap.add_argument("--eval-starts", type=int, default=1024)
    ap.add_argument("--set", nargs="+", default=[], metavar="FIELD=VALUE",
                    help="TrainConfig fields over the heading-general preset, e.g. env_steps_per_update=4")
    ap.add_argument("--out", default="/tmp/nogo_headings")
    args = ap.parse_args()
    torch.set_num_threads(1)
    extra = parse_set(args.set)
    s = builtin_scenario(args.scenario)
    vehicle, goal_map = vehicle_maps(s, args.headings, Path(args.out) / s.name)
    starts, headings = [], []
    for h, m in zip(grid_headings(args.headings), vehicle.maps, strict=False):
        pts = [(r.x, r.y) for r in m.rows if r.class_ == "feasible"]
        starts += pts
        headings += [h] * len(pts)
    starts, headings = np.array(starts), np.array(headings)
    goal = np.array([(r.x, r.y) for r in goal_map.rows if r.class_ == "feasible"])
    rng = np.random.default_rng(args.seed + 12345)
    random_starts = sample_starts(s, rng, args.eval_starts)
    random_headings = sample_headings(s, rng, random_starts, 1.0, 0.0)
    cfg = new_agent_config("general", s, budget_steps=args.budget, seed=args.seed, **HEADINGS_SETTINGS, **extra)
    model = make_model(cfg, make_env(s, cfg, 0))
    model.set_logger(Logger(folder=None, output_formats=[]))
    keep = KeepCheckpoints(s, cfg)
    t0 = time.perf_counter()
    model.learn(cfg.budget_steps, callback=keep)
    print(f"trained {time.perf_counter() - t0:.0f} s ({cfg.budget_steps} steps, seed {args.seed}"
          + "".join(f", {k} {v}" for k, v in extra.items()) + f"); {len(starts)} vehicle-feasible pairs, "
          f"{len(goal)} starts at the goal heading", flush=True)
    n = episode_length(s, cfg)
    cs = args.critic_search
    print(f"{'steps':>6} {'eval':>6} {'time':>5} | actor: {'pairs':>6} {'goal':>6} {'random':>6} | "
          f"critic {cs}: {'pairs':>6} {'goal':>6} {'random':>6}")
    last = []
    for (steps, policy), ev in zip(keep.kept, keep.history, strict=False):
        shares = []
        for k in (0, cs):
            p = dataclasses.replace(policy, critic_search=k)
            shares += [rollout(p, s, starts, headings, n_steps=n).success.mean(),
                       rollout(p, s, goal, initial_headings(s, goal), n_steps=n).success.mean(),
                       rollout(p, s, random_starts, random_headings, n_steps=n).success.mean()]
        v = [f"{x * 100:6.2f}" for x in shares]
        print(f"{steps:6d} {ev.success:6.3f} {ev.travel_time:5.2f} |        {v[0]} {v[1]} {v[2]} | "
              f"{' ' * len(str(cs))}         {v[3]} {v[4]} {v[5]}", flush=True)
        last = shares
    report(checkpoints=len(keep.kept), final_actor_pairs=last[0], final_critic_pairs=last[3])


if __name__ == "__main__":
    main()
