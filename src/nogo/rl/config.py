"""Training configuration of the RL agents: one frozen dataclass, every field documented (CleanRL's Args)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from nogo.envs.reward import RewardConfig

ALGOS = ("ddpg", "td3", "sac")
AGENT_KINDS = ("specialised", "general")


@dataclass(frozen=True)
class TrainConfig:
    """How an agent is trained. Defaults: the paper's DDPG (Gaussian noise of 5 degrees, small MLPs), with the
    settings that made it learn here: gamma 0.9, terminal terms, rewards scaled to about 1."""

    agent: str = "specialised"
    """``specialised`` (always starts at the scenario's start) or ``general`` (random starts)."""
    algo: str = "ddpg"
    """``ddpg`` (the paper's), ``td3`` or ``sac`` from Stable-Baselines3."""
    seed: int = 0
    """Seeds the networks, the exploration noise and the random starts: same seed, same agent (on CPU)."""
    noise: str = "gaussian"
    """Exploration noise: ``gaussian`` or ``ou`` (Ornstein-Uhlenbeck); the paper's eq. (3). Not used by SAC."""
    noise_deg: float = 5.0
    """Standard deviation of the exploration noise, degrees of heading change."""
    gamma: float = 0.9
    """Discount factor of eq. (4); 0.99 failed or needed 24 steps in the experiments behind this default."""
    learning_rate: float = 1e-3
    """Adam step size of actor and critic."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layers of actor and critic (the paper's Fig. 1: small MLPs)."""
    buffer_size: int = 200_000
    """Replay buffer capacity, transitions."""
    batch_size: int = 256
    """Minibatch size of each gradient step."""
    tau: float = 0.005
    """Polyak averaging rate of the target networks."""
    learning_starts: int = 2000
    """Random-action warm-up, environment steps, before learning starts."""
    n_envs: int = 8
    """Environments stepped together (in numpy)."""
    env_steps_per_update: int = 2
    """Environment steps per gradient step (4 learned from 1 of 4 seeds here, 2 from 3 of 4)."""
    until_reward: float | None = None
    """Stop when the evaluated return (the paper's eq. (8) summed, no terminal terms) reaches this..."""
    until_success: float = 1.0
    """... and the evaluated success rate reaches this (a return alone can be met without reaching the goal)."""
    until_travel_time: float | None = None
    """... and, where set, the evaluated mean travel time is at most this, seconds."""
    budget_steps: int = 60_000
    """Largest number of environment steps of this run (all attempts together)."""
    restart_after: int | None = 30_000
    """A new agent whose evaluations have not once reached the goal after this many steps starts again with
    the next seed (seed + 1, + 2, ...; recorded), while the budget lasts. None: never restart. DDPG from a
    fixed start sometimes settles early into circling at the turn limit; most runs that learn reach the goal
    within 25,000 steps here."""
    eval_every: int = 2000
    """Evaluate every this many environment steps."""
    near_zones: float = 0.0
    """General agent: share of training starts drawn from a ring three steps wide around the zones (the rest
    uniform in the bounds); those starts, headed into a zone, are the hardest."""
    n_eval_starts: int = 64
    """General agent: random starts used for evaluation (fixed by the seed)."""
    max_steps: int | None = None
    """Episode length in training; None takes the scenario's (24; a general agent uses 2 x that)."""
    reward: RewardConfig | None = None
    """Training reward; None: the paper's weights plus a goal bonus w1 / (1 - gamma), a penalty of half that
    for entering a zone, leaving the bounds or running out of steps, all scaled by (1 - gamma) / w1."""

    def __post_init__(self) -> None:
        from nogo.errors import NogoError
        if self.agent not in AGENT_KINDS:
            raise NogoError(f"agent must be one of {AGENT_KINDS}, got {self.agent!r}")
        if self.algo not in ALGOS:
            raise NogoError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        if self.noise not in ("gaussian", "ou"):
            raise NogoError(f"noise must be 'gaussian' or 'ou', got {self.noise!r}")
        for name in ("noise_deg", "learning_rate", "budget_steps", "eval_every", "n_envs", "batch_size"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise NogoError(f"{name} must be a non-negative number, got {value!r}")
        if not 0 < self.gamma < 1:
            raise NogoError(f"gamma must lie in (0, 1), got {self.gamma}")

    @property
    def training_reward(self) -> RewardConfig:
        """The reward the learner sees."""
        if self.reward is not None:
            return self.reward
        base = RewardConfig()
        bonus = base.w1 / (1 - self.gamma)
        return replace(base, goal_bonus=bonus, failure_penalty=bonus / 2, timeout_penalty=bonus / 2,
                       scale=(1 - self.gamma) / base.w1)
