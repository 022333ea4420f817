"""The ``nogo train`` and ``nogo plot-episode`` commands (imported by :mod:`nogo.cli`)."""

from __future__ import annotations

import argparse
import math

STAGE1 = {"noise_deg": 5.0, "until_reward": 11000.0, "until_travel_time": 5.75, "budget_steps": 60_000}
"""Defaults of a new specialised agent: the paper's first stage, 5 degrees of noise until its result, success
with a travel time of 5.75 s (23 steps), since a return alone can be met without reaching the goal. The
paper's 12,000 is 0.98 of what the exact path earns here (12,194) and a shorter path earns less (fewer steps
near the goal), so the return threshold is 11,000 (0.90 of the exact path's)."""
STAGE2 = {"noise_deg": 1.0, "until_reward": 11000.0, "until_travel_time": 5.5, "budget_steps": 60_000,
          "learning_rate": 3e-4, "eval_every": 1000}
"""Defaults of ``--resume``: the paper's second stage, smaller noise until its 5.5 s (22 steps). The paper's
18,000 is 1.48 times what the exact optimal path itself earns in this environment (12,194, see
``nogo.rl.rollout.reference_return``), so it cannot be the rule here; the travel time decides, with a return
of at least 11,000 (0.90 of the exact path's) and success."""
GENERAL = {"noise_deg": 5.0, "until_reward": None, "until_travel_time": None, "budget_steps": 150_000,
           "learning_rate": 5e-4, "near_zones": 0.3}
"""Defaults of a new general agent: a fixed budget (the paper gives no threshold for it); learning rate 5e-4
and 30 % of the training starts in a ring three steps wide around the zone (uniform starts alone: 96.9 % of
the grid for two seeds of three; with the ring, 97.1 % and 97.5 %)."""


def add_train_commands(sub, add_scenario_args, positive_int) -> None:
    t = sub.add_parser("train", help="train an RL agent (DDPG as in the paper; TD3, SAC)")
    add_scenario_args(t, with_start=False)
    t.add_argument("--agent", choices=("specialised", "general"), default="specialised")
    t.add_argument("--algo", choices=("ddpg", "td3", "sac"), default="ddpg")
    t.add_argument("--noise", choices=("gaussian", "ou"), default="gaussian")
    t.add_argument("--noise-deg", type=float, help="exploration noise, degrees (default 5; resume: 1)")
    t.add_argument("--until-reward", type=float, help="stop at this evaluated return (with success)")
    t.add_argument("--until-time", type=float, help="... and at most this travel time, seconds")
    t.add_argument("--until-success", type=float, help="... and at least this success rate (default 1)")
    t.add_argument("--budget-steps", type=positive_int, help="largest number of environment steps")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--resume", metavar="FILE.zip", help="continue a saved agent with the new settings")
    t.add_argument("--out", metavar="FILE.zip", help="where to save (default: the --resume file)")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    t.set_defaults(run=_cmd_train)

    e = sub.add_parser("plot-episode", help="the paper's Figs. 3-4: path, reward and action per step")
    add_scenario_args(e)
    e.add_argument("--agent", required=True, metavar="FILE.zip")
    e.add_argument("--steps", type=positive_int, metavar="N")
    e.add_argument("--force", action="store_true")
    e.add_argument("--out", required=True, metavar="PNG")
    e.set_defaults(run=_cmd_plot_episode)


def _overrides(args: argparse.Namespace) -> dict:
    given = {"noise_deg": args.noise_deg, "until_reward": args.until_reward, "until_travel_time": args.until_time,
             "until_success": args.until_success, "budget_steps": args.budget_steps}
    return {k: v for k, v in given.items() if v is not None}


def _cmd_train(args: argparse.Namespace) -> int:
    from nogo.errors import NogoError
    from nogo.rl.config import TrainConfig
    from nogo.rl.train import resume, train
    if args.resume:
        agent = resume(args.resume, out=args.out, progress=not args.no_progress, **{**STAGE2, **_overrides(args)})
    else:
        if not args.out:
            raise NogoError("--out FILE.zip is required for a new agent")
        from nogo.cli import load_cli_scenario
        defaults = STAGE1 if args.agent == "specialised" else GENERAL
        config = TrainConfig(agent=args.agent, algo=args.algo, noise=args.noise, seed=args.seed,
                             **{**defaults, **_overrides(args)})
        agent = train(load_cli_scenario(args), config, args.out, progress=not args.no_progress)
    print(format_stage(agent))
    return 0


def format_stage(agent) -> str:
    st = agent.info.stages[-1]
    ev = st["evaluations"][-1] if st["evaluations"] else {}
    frac = st["until_reward_fraction"]
    lines = [
        f"agent saved to {agent.path}",
        f"  stage {len(agent.info.stages)}: stopped on {st['stopped']} after {st['env_steps']} env steps, "
        f"{st['wall_seconds']:.1f} s (total {agent.info.env_steps} steps)"
        + (f"; {len(st['attempts'])} attempts (seeds {', '.join(str(a['seed']) for a in st['attempts'])}), "
           f"{st['env_steps_all_attempts']} steps, {st['wall_seconds_all_attempts']:.1f} s in all"
           if len(st.get("attempts", [])) > 1 else ""),
        f"  noise {st['noise_deg']:g} deg; stop rule: return >= {st['until_reward']} "
        + (f"({frac:.3f} of the exact path's {st['reference_return']:.0f})" if frac else "")
        + f", success >= {st['until_success']:g}"
        + (f", travel time <= {st['until_travel_time']:g} s" if st["until_travel_time"] else ""),
    ]
    if ev:
        tt = ev["travel_time"]
        lines.append(f"  last evaluation: success {ev['success']:.0%}, return {ev['return']:.0f}, travel time "
                     + (f"{tt:.2f} s ({round(tt / agent.scenario.dt)} steps)" if not math.isnan(tt) else "-"))
    return "\n".join(lines)


def _cmd_plot_episode(args: argparse.Namespace) -> int:
    from nogo.cli import load_cli_scenario
    from nogo.planners import plan
    from nogo.plots import plot_episode, save_figure
    scenario = load_cli_scenario(args)
    result = plan(scenario, "ddpg", agent=args.agent, steps=args.steps, force=args.force)
    save_figure(plot_episode(scenario, result, title=f"{result.method} agent {args.agent}"), args.out)
    print(f"episode figure written to {args.out} ({result.reason}, {result.details['steps']} steps)")
    return 0
