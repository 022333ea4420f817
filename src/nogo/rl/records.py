"""The typed records of a training run, as an agent file keeps them: evaluations, attempts, stages, and the
training config read back from one."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from nogo.envs.reward import RewardConfig
from nogo.errors import NogoError
from nogo.rl.config import TrainConfig

STOP_REASONS = ("threshold", "budget", "stalled", "gave_up", "interrupted")
"""Why a training run stopped: its rule was met, its step budget ran out, its best evaluation stopped
improving (``patience``), it never reached the goal and made way for a new attempt (:func:`attempt_seed`), or
Ctrl-C / SIGTERM."""


@dataclass(frozen=True)
class Evaluation:
    """One deterministic evaluation during training."""

    mean_return: float
    """Mean return of eq. (8) over the evaluation starts (no terminal terms)."""
    success: float
    """Share of the evaluation starts from which the goal's neighbourhood was reached."""
    travel_time: float
    """Mean travel time of the successful rollouts, steps x T_s, seconds (nan when none)."""
    env_steps: int = 0
    """Environment steps trained when it was taken."""
    steps_over_optimum: float = math.nan
    """Mean over the successful rollouts of their steps less the step vehicle's fewest from the same start
    (nan when none succeeded, or in a record older than this field)."""


def attempt_seed(seed: int, attempt: int) -> int:
    """The seed of attempt ``attempt`` (0, 1, ...) of a training run with ``seed``: the seed itself, then for each
    restart one drawn from (seed, attempt) by numpy's SeedSequence, in [0, 2**32). Not seed + 1: that is
    another run's seed, so a sweep over seeds 0..4 whose seed 2 restarted would hold seed 3's agent twice."""
    return seed if attempt == 0 else int(np.random.SeedSequence([seed, attempt]).generate_state(1)[0])


@dataclass(frozen=True)
class Attempt:
    """One attempt of a training run (a new agent restarts with a new seed, :func:`attempt_seed`, when it never
    reaches the goal)."""

    seed: int
    env_steps: int
    stopped: str


@dataclass(frozen=True)
class Stage:
    """One training run of an agent (the paper's stages): its settings, how it went, why it stopped."""

    config: TrainConfig
    stopped: str
    """One of :data:`STOP_REASONS`."""
    env_steps: int
    """Environment steps of this run (of its last attempt)."""
    wall_seconds: float
    evaluations: tuple[Evaluation, ...]
    reference_return: float
    """Return of eq. (8) along the exact optimal path (the yardstick of ``until_reward``)."""
    reference_steps: int
    restored_best: Evaluation | None = None
    """Where the budget ended on a worse policy, the best evaluation, whose policy was restored."""
    attempts: tuple[Attempt, ...] = ()
    """A new agent's attempts (one per seed tried); empty for a resumed stage."""
    env_steps_all_attempts: int = 0
    wall_seconds_all_attempts: float = 0.0

    @property
    def until_reward_fraction(self) -> float | None:
        """The return threshold as a share of the exact path's return."""
        r = self.config.until_reward
        return r / self.reference_return if r and self.reference_return else None

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Stage:
        d = dict(data)
        d["config"] = config_from_dict(d["config"])
        d["evaluations"] = tuple(Evaluation(**e) for e in d["evaluations"])
        d["restored_best"] = Evaluation(**d["restored_best"]) if d.get("restored_best") else None
        d["attempts"] = tuple(Attempt(**a) for a in d.get("attempts", ()))
        return cls(**d)


ADDED_LATER: dict[str, Any] = {"until_steps_over_optimum": None, "random_headings": 0.0, "retry_failures": 0.0,
                               "observation": "state", "action_search": 0, "auto_headings": 0.0,
                               "policy_delay": None, "eval_critic_search": 0}
"""Fields newer than some agent files, with the value that means what those files did (no such rule, no
random headings, no retries, the algorithm's own policy delay, evaluations by the actor alone); any other
missing field is refused."""


def config_from_dict(data: dict[str, Any]) -> TrainConfig:
    """A TrainConfig from :func:`dataclasses.asdict` output (as saved in an agent file); every field must be
    there (a missing one would silently take the current default)."""
    if not isinstance(data, dict):
        raise NogoError(f"the training config must be a table, got {type(data).__name__}")
    data = {**ADDED_LATER, **data}
    missing = [f.name for f in dataclasses.fields(TrainConfig) if f.name not in data]
    if missing:
        raise NogoError(f"the training config lacks {', '.join(missing)}")
    cfg = dict(data)
    cfg["net_arch"] = tuple(cfg["net_arch"])
    if cfg.get("reward"):
        reward = dict(cfg["reward"])
        reward["covariance"] = tuple(tuple(row) for row in reward["covariance"])
        cfg["reward"] = RewardConfig(**reward)
    return TrainConfig(**cfg)
