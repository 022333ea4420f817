"""``nogo train`` (a new agent, or ``--resume`` one) and ``nogo plot-episode`` (the paper's Figs. 3-4).

Every field of :class:`nogo.rl.config.TrainConfig` is a flag; a new agent starts from its kind's preset
(:func:`nogo.rl.config.new_agent_config`), a resumed one from its next stage
(:func:`nogo.rl.config.next_stage_config`), and the flags given change either.
"""

from __future__ import annotations

import argparse
import math

from nogo.cli.common import (
    EXIT_INTERRUPTED,
    add_flags,
    add_scenario_args,
    config_flags,
    field_docs,
    given,
    image_path,
    load_cli_scenario,
    single_threaded_torch,
)
from nogo.errors import NogoError
from nogo.planners import plan
from nogo.planners.agent import AgentConfig
from nogo.planners.base import require
from nogo.rl.agent import convert_agent, read_info
from nogo.rl.config import PRESETS, TrainConfig, new_agent_config

TRAIN_FLAGS = config_flags(TrainConfig, exclude=("agent",))
AGENT_FLAGS = config_flags(AgentConfig)


def add_commands(sub) -> None:
    t = sub.add_parser("train", help="train an RL agent (DDPG as in the paper; TD3, SAC)")
    add_scenario_args(t, with_start=False)
    t.add_argument("--resume", metavar="FILE.zip", help="continue a saved agent (its next stage, or the "
                                                        "interrupted one) with the flags given changed")
    t.add_argument("--out", metavar="FILE.zip", help="where to save (default: the --resume file)")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    t.add_argument("--agent", choices=PRESETS, help="the preset of a new agent: specialised (the paper's, from "
                   "the scenario's start; the default), general (random starts) or heading-general (random starts "
                   "and start headings)")
    t.add_argument("--force", action="store_true", help="replace an agent already at --out (refused otherwise)")
    t.add_argument("--trust", action="store_true", help="--resume an agent file of the older pickled layout "
                   "(unpickling runs any code it holds: only a file whose source you trust)")
    add_flags(t.add_argument_group("training settings (nogo.rl.config.TrainConfig)"), TRAIN_FLAGS,
              field_docs(TrainConfig))
    t.set_defaults(run=_cmd_train)

    c = sub.add_parser("convert-agent", help="save an agent file of the older pickled layout in the one that "
                       "holds no code (it is unpickled once: only a file whose source you trust)")
    c.add_argument("file", metavar="FILE.zip")
    c.add_argument("--out", metavar="FILE.zip", help="where to save (default: in its place)")
    c.add_argument("--trust", action="store_true", required=True, help="you trust the file's source")
    c.set_defaults(run=_cmd_convert)

    e = sub.add_parser("plot-episode", help="the paper's Figs. 3-4: path, reward and action per step")
    add_scenario_args(e)
    add_flags(e, AGENT_FLAGS, field_docs(AgentConfig))
    e.add_argument("--out", required=True, metavar="IMAGE", type=image_path)
    e.set_defaults(run=_cmd_plot_episode)


def _cmd_train(args: argparse.Namespace) -> int:
    require("stable_baselines3", "nogo train")
    from nogo.rl.train import resume, train
    changes = given(args, TRAIN_FLAGS)
    single_threaded_torch()
    if args.resume:
        if args.agent:
            raise NogoError("--agent cannot change with --resume: a resumed agent keeps its agent kind")
        if args.scenario:
            raise NogoError("--scenario cannot change with --resume: the agent carries its scenario")
        agent = resume(args.resume, out=args.out, progress=not args.no_progress, trust=args.trust,
                       overwrite=args.force, **changes)
    else:
        if not args.out:
            raise NogoError("--out FILE.zip is required for a new agent")
        scenario = load_cli_scenario(args)
        config = new_agent_config(args.agent or "specialised", scenario, **changes)
        agent = train(scenario, config, args.out, progress=not args.no_progress, overwrite=args.force)
    print(format_stage(agent))
    return EXIT_INTERRUPTED if agent.info.stages[-1].stopped == "interrupted" else 0


def _cmd_convert(args: argparse.Namespace) -> int:
    require("stable_baselines3", "nogo convert-agent")
    print(f"agent saved to {convert_agent(args.file, args.out)} (holds no code)")
    return 0


def format_stage(agent) -> str:
    st = agent.info.stages[-1]
    cfg = st.config
    ev = st.evaluations[-1] if st.evaluations else None
    frac = st.until_reward_fraction
    lines = [
        f"agent saved to {agent.path}",
        f"  stage {len(agent.info.stages)}: stopped on {st.stopped} after {st.env_steps} env steps, "
        f"{st.wall_seconds:.1f} s (total {agent.info.env_steps} steps)"
        + (f"; {len(st.attempts)} attempts (seeds {', '.join(str(a.seed) for a in st.attempts)}), "
           f"{st.env_steps_all_attempts} steps, {st.wall_seconds_all_attempts:.1f} s in all"
           if len(st.attempts) > 1 else ""),
        f"  noise {cfg.noise_deg:g} deg; stop rule: {stop_rule(cfg, st, frac)}",
    ]
    if st.stopped == "interrupted":
        lines.append("  interrupted: run the same --resume to continue this stage with its own settings")
    if ev is not None:
        tt = ev.travel_time
        lines.append(f"  last evaluation: success {ev.success:.0%}, return {ev.mean_return:.0f}, travel time "
                     + (f"{tt:.2f} s ({round(tt / agent.scenario.dt)} steps)" if not math.isnan(tt) else "-")
                     + ("" if math.isnan(ev.steps_over_optimum) else
                        f", {ev.steps_over_optimum:+.2f} steps over the step vehicle's fewest"))
    return "\n".join(lines)


def stop_rule(cfg, st, frac) -> str:
    """The stopping rule in words."""
    if not cfg.has_rule:
        return f"none: the whole budget of {cfg.budget_steps} steps"
    parts = [f"success >= {cfg.until_success:g}"]
    if cfg.until_reward is not None:
        parts.append(f"return >= {cfg.until_reward}"
                     + (f" ({frac:.3f} of the exact path's {st.reference_return:.0f})" if frac else ""))
    if cfg.until_travel_time is not None:
        parts.append(f"travel time <= {cfg.until_travel_time:g} s")
    if cfg.until_steps_over_optimum is not None:
        k = cfg.until_steps_over_optimum
        parts.append("the step vehicle's fewest steps" if k == 0 else f"at most {k} steps over the fewest")
    rule = ", ".join(parts)
    return rule if cfg.patience is None else f"{rule}; or {cfg.patience} steps without a better success or time"


def _cmd_plot_episode(args: argparse.Namespace) -> int:
    from nogo.plots import plot_episode, save_figure
    scenario = load_cli_scenario(args)
    options = given(args, AGENT_FLAGS)
    if not options.get("agent"):
        raise NogoError("plot-episode needs --agent FILE.zip")
    result = plan(scenario, read_info(options["agent"]).algo, **options)
    written = save_figure(plot_episode(scenario, result, title=f"{result.method} agent {options['agent']}"), args.out)
    print(f"episode figure written to {written} ({result.reason}, {result.details['steps']} steps)")
    return 0
