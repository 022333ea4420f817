"""Training with Stable-Baselines3, the paper's way: periodic deterministic evaluation, stop on a threshold,
then resume with smaller noise (its section "Training and testing"). Ctrl-C (``KeyboardInterrupt``) saves a
checkpoint whose stage is recorded as ``interrupted``; :func:`resume` continues it with its own settings.

Library functions leave process state alone: the thread count of torch and signal handlers are the caller's
(the CLI sets both)."""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import Logger

from nogo.errors import NogoError
from nogo.layouts import TUNING, random_layouts
from nogo.locks import take_lock
from nogo.result import judge_plans
from nogo.rl.agent import Agent, load_agent, load_buffer, make_info, read_info, save_agent
from nogo.rl.config import TrainConfig, next_stage_config
from nogo.rl.model import episode_length, learner_settings, make_env, make_model, make_noise
from nogo.rl.policy import NumpyPolicy
from nogo.rl.records import Attempt, Evaluation, Stage, attempt_seed
from nogo.rl.rollout import reference_return, rollout
from nogo.scenario import Scenario
from nogo.vehicles.step import initial_headings, sample_headings, sample_starts
from nogo.vehicles.step_optimum import StepOptimum, StepOptimumConfig
from nogo.vehicles.step_optimum.config import check_step_zones

LAYOUT_EVAL_STARTS = 4
"""Starts an any-layout agent's evaluation rolls out from on each of its layouts."""
FIXED_ON_RESUME = ("agent", "algo", "net_arch", "n_envs", "buffer_size", "observation")
"""Settings a resumed agent cannot change: its kind, algorithm, network shapes and observation layout are in
its networks, the number of environments and the capacity in its replay buffer."""


def evaluation_starts(scenario: Scenario, config: TrainConfig) -> tuple[np.ndarray, np.ndarray]:
    """The starts and start headings evaluations roll out from (fixed by the seed)."""
    if config.agent == "specialised":
        starts = np.array([scenario.start], dtype=float)
        return starts, initial_headings(scenario, starts)
    rng = np.random.default_rng(config.seed + 7919)
    starts = sample_starts(scenario, rng, config.n_eval_starts)
    return starts, sample_headings(scenario, rng, starts, config.random_headings, config.auto_headings)


@dataclasses.dataclass(frozen=True)
class EvaluationCase:
    """Where an evaluation rolls out: a scenario, its starts and start headings, and the fewest steps from each
    (nan where unknown or not needed)."""

    scenario: Scenario
    starts: np.ndarray
    headings: np.ndarray
    optimum: np.ndarray


def evaluation_cases(scenario: Scenario, config: TrainConfig) -> list[EvaluationCase]:
    """The evaluation's cases: the scenario's :func:`evaluation_starts`; for an any-layout agent, layouts of the
    tuning stream (:func:`nogo.layouts.random_layouts` of its seed, which training never draws), each from its
    start and :data:`LAYOUT_EVAL_STARTS` - 1 drawn as training draws them."""
    if config.agent == "any-layout":
        rng = np.random.default_rng(config.seed + 7919)
        layouts = random_layouts(config.n_eval_starts, config.seed, TUNING, like=scenario)
        pairs = [(s, np.vstack([s.start, sample_starts(s, rng, LAYOUT_EVAL_STARTS - 1, config.near_zones)]))
                 for s in layouts]
        pairs = [(s, p, initial_headings(s, p)) for s, p in pairs]
    else:
        pairs = [(scenario, *evaluation_starts(scenario, config))]
    return [EvaluationCase(s, p, h, fewest_steps(s, p, config, h)) for s, p, h in pairs]


def fewest_steps(scenario: Scenario, starts: np.ndarray, config: TrainConfig,
                 headings: np.ndarray | None = None) -> np.ndarray:
    """The step vehicle's fewest steps from each start (``--method step-optimum``: proven where its bound closes,
    else the fewest found); nan where it found no path. Only where a rule on steps needs it."""
    if config.until_steps_over_optimum is None:
        return np.full(len(starts), np.nan)
    optimum = StepOptimum(StepOptimumConfig(steps=episode_length(scenario, config)))
    plans = judge_plans(scenario, optimum.plan_many(scenario, starts, headings), stop_at_goal=True)
    return np.array([p.details["steps"] if p.success else np.nan for p in plans], dtype=float)


def evaluate(model, scenario: Scenario, config: TrainConfig, starts: np.ndarray, env_steps: int = 0,
             optimum: np.ndarray | None = None, headings: np.ndarray | None = None) -> Evaluation:
    """Deterministic rollouts from the evaluation starts (with the config's ``eval_critic_search``): mean
    return (eq. 8, no terminal terms), success rate, mean travel time of the successful ones (steps x T_s),
    and their mean steps over ``optimum`` (the fewest steps from each start)."""
    if headings is None:
        headings = initial_headings(scenario, starts)
    optimum = np.full(len(starts), np.nan) if optimum is None else optimum
    return evaluate_cases(model, [EvaluationCase(scenario, starts, headings, optimum)], config, env_steps)


def evaluate_cases(model, cases: list[EvaluationCase], config: TrainConfig, env_steps: int = 0) -> Evaluation:
    """:func:`evaluate` over every case together: the means over all their starts."""
    policy = NumpyPolicy.from_sb3(model, config.observation, config.eval_critic_search)
    returns, ok, seconds, over = [], [], [], []
    for c in cases:
        r = rollout(policy, c.scenario, c.starts, c.headings, n_steps=episode_length(c.scenario, config))
        returns.append(r.returns)
        ok.append(r.success)
        seconds.append(r.n_steps * c.scenario.dt)
        over.append(r.n_steps - c.optimum)
    returns, ok, seconds, over = (np.concatenate(v) for v in (returns, ok, seconds, over))
    known = ok & np.isfinite(over)
    return Evaluation(float(returns.mean()), float(ok.mean()), float(seconds[ok].mean()) if ok.any() else math.nan,
                      int(env_steps), float(over[known].mean()) if known.any() else math.nan)


def met(evaluation: Evaluation, config: TrainConfig) -> bool:
    """The stopping rule: the success rate, and every target that is set (return, travel time, steps over the
    optimum), reached; never without a target."""
    if not config.has_rule:
        return False
    checks = [evaluation.success >= config.until_success]
    if config.until_reward is not None:
        checks.append(evaluation.mean_return >= config.until_reward)
    if config.until_travel_time is not None:
        checks.append(evaluation.travel_time <= config.until_travel_time + 1e-9)
    if config.until_steps_over_optimum is not None:
        checks.append(evaluation.steps_over_optimum <= config.until_steps_over_optimum + 1e-9)
    return all(checks)


class EvalStop(BaseCallback):
    """Every ``eval_every`` environment steps: evaluate, record, and stop training when :func:`met`."""

    def __init__(self, scenario: Scenario, config: TrainConfig, on_eval: Callable[[Evaluation], None] | None = None,
                 give_up_after: int | None = None):
        super().__init__()
        self.scenario, self.config, self.on_eval = scenario, config, on_eval
        self.give_up_after = give_up_after
        self.cases = evaluation_cases(scenario, config)
        self.history: list[Evaluation] = []
        self.reached = self.gave_up = self.stalled = False
        self._next = self._first = self._improved = 0
        self.best: tuple | None = None
        self.best_state: dict | None = None
        self.best_eval: Evaluation | None = None

    def _on_training_start(self) -> None:
        self._first = self._improved = self.num_timesteps
        self._next = self.num_timesteps + self.config.eval_every

    def _on_step(self) -> bool:
        if self.num_timesteps < self._next:
            return True
        self._next += self.config.eval_every
        ev = evaluate_cases(self.model, self.cases, self.config, self.num_timesteps)
        self.history.append(ev)
        if self.on_eval:
            self.on_eval(ev)
        score = _score(ev)
        if self.best is None or score[:2] > self.best[:2]:  # patience counts success and time, not return
            self._improved = self.num_timesteps
        if self.best is None or score > self.best:
            self.best, self.best_eval = score, ev
            self.best_state = copy.deepcopy(self.model.policy.state_dict())
        self.reached = met(ev, self.config)
        never = not any(e.success > 0 for e in self.history)
        if self.give_up_after and never and self.num_timesteps - self._first >= self.give_up_after:
            self.gave_up = True
        patience = self.config.patience
        if patience is not None and not never and self.num_timesteps - self._improved >= patience:
            self.stalled = True
        return not (self.reached or self.gave_up or self.stalled)


def _score(ev: Evaluation) -> tuple:
    """Order of evaluations: success rate, then shorter travel time, then return."""
    tt = ev.travel_time
    return (ev.success, -tt if not math.isnan(tt) else -math.inf, ev.mean_return)


class Progress(BaseCallback):
    """A tqdm bar over the step budget, showing the last evaluation."""

    def __init__(self, total: int):
        super().__init__()
        self.total, self.bar, self._last = total, None, 0

    def _on_training_start(self) -> None:
        from tqdm import tqdm
        self.bar = tqdm(total=self.total, unit="step", desc="training", dynamic_ncols=True)
        self._last = self.num_timesteps

    def _on_step(self) -> bool:
        self.bar.update(self.num_timesteps - self._last)
        self._last = self.num_timesteps
        return True

    def show(self, ev: Evaluation) -> None:
        if self.bar is not None:
            self.bar.set_postfix(success=f"{ev.success:.0%}", ret=f"{ev.mean_return:.0f}",
                                 time=f"{ev.travel_time:.2f}")

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _restore_best(model, stop: EvalStop) -> Evaluation | None:
    """At the end of the budget, go back to the best evaluated policy if the last evaluation was worse
    (SB3's EvalCallback keeps a best model the same way); returns that evaluation."""
    if stop.best_state is None or not stop.history or _score(stop.history[-1]) >= stop.best:
        return None
    model.policy.load_state_dict(stop.best_state)
    return stop.best_eval


def train(scenario: Scenario, config: TrainConfig, out: str | Path, progress: bool = False,
          overwrite: bool = False) -> Agent:
    """Train a new agent with ``config`` and save it to ``out`` (also when interrupted by Ctrl-C), which is
    locked meanwhile and must not hold an agent unless ``overwrite``. An attempt that never reaches the goal
    within ``restart_after`` steps is replaced by one with a new seed (:func:`nogo.rl.records.attempt_seed`)."""
    check_step_zones(scenario, "training an agent")
    with destination(out, overwrite) as path:
        return _train(scenario, config, path, progress)


def _train(scenario: Scenario, config: TrainConfig, out: Path, progress: bool) -> Agent:
    attempts, used, t0 = [], 0, time.perf_counter()
    while True:
        seed = attempt_seed(config.seed, len(attempts))
        left = config.budget_steps - used
        last = config.restart_after is None or not config.has_rule or left <= config.restart_after
        cfg = dataclasses.replace(config, seed=seed)
        env = make_env(scenario, cfg, stage=0)
        agent = Agent(make_model(cfg, env), make_info(scenario, cfg))
        stage = _run(agent, scenario, dataclasses.replace(cfg, budget_steps=left), reset=True, progress=progress,
                     give_up_after=None if last else config.restart_after)
        attempts.append(Attempt(seed, stage.env_steps, stage.stopped))
        used += stage.env_steps
        if stage.stopped != "gave_up":
            break
    agent.info.stages.append(dataclasses.replace(
        stage, config=dataclasses.replace(config, seed=seed), attempts=tuple(attempts),
        env_steps_all_attempts=used, wall_seconds_all_attempts=time.perf_counter() - t0))
    save_agent(agent, out)
    return agent


def resume(path: str | Path, out: str | Path | None = None, progress: bool = False, trust: bool = False,
           overwrite: bool = False, **changes) -> Agent:
    """Continue a saved agent (weights, replay buffer, step count). An interrupted stage continues with its
    own settings and the steps it had left; a finished one goes on to the next stage
    (:func:`nogo.rl.config.next_stage_config`); ``changes`` override either, e.g.
    ``resume("a.zip", noise_deg=1, until_reward=12000)``. The agent kind and algorithm cannot change;
    ``trust`` loads an agent of the older pickled layout (:func:`~nogo.rl.agent.load_agent`). Saved in place
    by default; another ``out`` that holds an agent is replaced only with ``overwrite``."""
    read_info(path)  # a missing or unreadable agent is refused before anything is locked or written
    with destination(out or path, overwrite, source=path) as out_path:
        return _resume(Path(path), out_path, progress, trust, changes)


def _resume(path: Path, out: Path, progress: bool, trust: bool, changes: dict) -> Agent:
    info = read_info(path)
    previous = info.train_config
    for name in FIXED_ON_RESUME:
        asked = tuple(changes[name]) if isinstance(changes.get(name), list) else changes.get(name)
        if name in changes and asked != getattr(previous, name):
            raise NogoError(f"a resumed agent keeps its {name} ({getattr(previous, name)!r}); "
                            f"train a new agent for {name} {changes[name]!r}")
    scenario = info.scenario_
    config = next_stage_config(info.stages, **changes)
    env = make_env(scenario, config, stage=len(info.stages))
    agent = load_agent(path, env=env, trust=trust)
    agent.info.config = dataclasses.asdict(config)
    load_buffer(agent, path, trust=trust)
    if config.algo != "sac":
        agent.model.action_noise = make_noise(config, scenario.max_turn)
    for name, value in learner_settings(config).items():  # SB3 keeps the values it was saved with otherwise
        setattr(agent.model, name, value)
    agent.model.learning_rate = config.learning_rate
    agent.model._setup_lr_schedule()  # SB3 keeps the schedule it was saved with otherwise
    agent.model.set_random_seed(config.seed + 1000 * len(info.stages))
    agent.info.stages.append(_run(agent, scenario, config, reset=False, progress=progress))
    save_agent(agent, out)
    return agent


@contextlib.contextmanager
def destination(out: str | Path, overwrite: bool = False, source: str | Path | None = None) -> Iterator[Path]:
    """The agent file ``out`` (:func:`check_destination`), locked while training writes it; an agent already
    there is refused unless ``overwrite`` or it is the ``source`` being resumed in place."""
    path = check_destination(out)
    lock = take_lock(path.with_name(f".{path.name}.lock"), f"the agent {str(path)!r}")
    try:
        in_place = source is not None and Path(source).resolve() == path.resolve()
        if path.exists() and not (overwrite or in_place):
            raise NogoError(f"{str(path)!r} already holds an agent; choose another --out, or replace it with "
                            "--force (overwrite=True)")
        yield path
    finally:
        if lock is not None:
            lock.close()


def check_destination(out: str | Path) -> Path:
    """The ``.zip`` path an agent will be saved to, checked writable before any training is spent on it."""
    path = Path(out)
    if path.suffix != ".zip":
        path = path.with_suffix(".zip")
    probe = path.with_name(f".{path.name}.probe")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(probe, "wb"):
            pass
        probe.unlink()
    except OSError as exc:
        raise NogoError(f"cannot write the agent to {str(path)!r}: {exc.strerror or exc}") from None
    if path.is_dir():
        raise NogoError(f"cannot write the agent to {str(path)!r}: it is a folder")
    return path


def _run(agent: Agent, scenario: Scenario, config: TrainConfig, reset: bool, progress: bool,
         give_up_after: int | None = None) -> Stage:
    """One training run of ``agent`` with ``config``; returns its record (not yet appended)."""
    bar = Progress(config.budget_steps) if progress else None
    stop = EvalStop(scenario, config, on_eval=bar.show if bar else None, give_up_after=give_up_after)
    callbacks = CallbackList([c for c in (stop, bar) if c is not None])
    start_steps, t0, why = agent.model.num_timesteps, time.perf_counter(), "budget"
    agent.model.set_logger(Logger(folder=None, output_formats=[]))  # SB3's own would leave a /tmp/SB3-* folder
    try:
        agent.model.learn(config.budget_steps, callback=callbacks, reset_num_timesteps=reset)
        if stop.reached:
            why = "threshold"
        elif stop.gave_up:
            why = "gave_up"
        elif stop.stalled:
            why = "stalled"
    except KeyboardInterrupt:
        why = "interrupted"
    restored = _restore_best(agent.model, stop) if why in ("budget", "stalled") else None
    agent.info.env_steps = int(agent.model.num_timesteps)
    ref, ref_steps = reference_return(scenario)
    return Stage(config, why, int(agent.model.num_timesteps - start_steps), time.perf_counter() - t0,
                 tuple(stop.history), ref, ref_steps, restored)
