"""Training configuration of the RL agents: one frozen dataclass, every field documented (CleanRL's Args),
and the stage presets as values of it (the records of a training run: :mod:`nogo.rl.records`).

Presets: :data:`SPECIALISED_STAGE1` (a new specialised agent), :func:`specialised_stage2` (its second stage),
:data:`GENERAL` (a new general agent); :func:`new_agent_config` and :func:`next_stage_config` pick among them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Literal

from nogo.envs.reward import RewardConfig
from nogo.errors import NogoError
from nogo.rl.observation import check_observation
from nogo.rl.policy import check_critic_search
from nogo.scenario import Scenario, check_steps
from nogo.validation import check_number, check_whole

ALGOS = ("ddpg", "td3", "sac")
"""Stable-Baselines3 algorithms an agent can be trained with (the paper's is DDPG)."""
AGENT_KINDS = ("specialised", "general", "any-layout")
"""A specialised agent starts at its scenario's start, a general one anywhere in its scenario, an any-layout one
anywhere in a new random layout each episode (:mod:`nogo.layouts`)."""


MAX_STEPS = 100_000_000
"""Most environment steps a budget, a buffer or a schedule may name."""
MAX_LAYERS, MAX_WIDTH = 8, 4096
"""Most hidden layers, and units a layer, of the networks."""
WHOLE_LIMITS = {"seed": (0, 2**32 - 1), "n_envs": (1, 256), "batch_size": (1, 65_536), "eval_every": (1, MAX_STEPS),
                "budget_steps": (1, MAX_STEPS), "buffer_size": (1, 10_000_000), "learning_starts": (0, MAX_STEPS),
                "env_steps_per_update": (1, 1_000), "n_eval_starts": (1, 100_000)}
"""The whole-number fields of :class:`TrainConfig` and their ranges (a seed as numpy and torch take one)."""


@dataclass(frozen=True)
class TrainConfig:
    """How an agent is trained. Defaults: the paper's DDPG (Gaussian noise of 5 degrees, small MLPs), with the
    settings that made it learn here: gamma 0.9, terminal terms, rewards scaled to about 1."""

    agent: Literal["specialised", "general", "any-layout"] = "specialised"
    """``specialised`` (always starts at the scenario's start), ``general`` (random starts) or ``any-layout``
    (random starts on a new random layout each episode; plans on any scenario of the same dynamics)."""
    algo: Literal["ddpg", "td3", "sac"] = "ddpg"
    """``ddpg`` (the paper's), ``td3`` or ``sac`` from Stable-Baselines3."""
    seed: int = 0
    """Seeds the networks, the exploration noise and the random starts: same seed, same agent (on CPU)."""
    noise: Literal["gaussian", "ou"] = "gaussian"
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
    until_steps_over_optimum: int | None = None
    """Stop when the evaluated success rate reaches ``until_success`` and the successful rollouts take on
    average at most this many steps more than the step vehicle's fewest from their starts (0: the optimum;
    ``--method step-optimum``); with ``until_reward`` and ``until_travel_time``, all must hold."""
    budget_steps: int = 60_000
    """Largest number of environment steps of this run (all attempts together)."""
    restart_after: int | None = 30_000
    """A new agent whose evaluations have not once reached the goal after this many steps starts again with
    a new seed (:func:`nogo.rl.records.attempt_seed`; recorded), while the budget lasts. None: never restart.
    DDPG from a fixed start sometimes settles early into circling at the turn limit; most runs that learn reach the goal
    within 25,000 steps here."""
    patience: int | None = None
    """Stop the run once its best evaluation's success and travel time have not improved for this many
    environment steps, the goal reached by then; the best policy is kept. None: run to the rule or the
    budget. A specialised agent one step above the proven optimum otherwise spends its whole budget there."""
    eval_every: int = 2000
    """Evaluate every this many environment steps."""
    near_zones: float = 0.0
    """General agent: share of training starts drawn from a ring three steps wide around the zones (the rest
    uniform in the bounds); those starts, headed into a zone, are the hardest."""
    random_headings: float = 0.0
    """General agent: share of training and evaluation starts headed uniformly at random instead of at the
    goal (the observation carries the heading, so one agent learns them all); 0: the paper's rule."""
    auto_headings: float = 0.0
    """General agent: share of training and evaluation starts headed along the first leg of the free
    vehicle's exact shortest path (the smart heading, ``start_heading = "auto"``) instead of at the goal, so
    that one agent serves both rules; at most 1 - ``random_headings``; 0: none."""
    retry_failures: float = 0.0
    """General and any-layout agents: share of training episodes started again from the start poses (and
    layouts) of recent failed episodes (a curriculum on the agent's own misses); 0: none."""
    observation: Literal["state", "zones", "bounds", "nearest"] = "state"
    """What the networks see (:mod:`nogo.rl.observation`): ``state``, the paper's scaled [x, y, phi]; or
    ``zones``, that and the goal's and every zone's distance and bearing from the vehicle; ``bounds``, that and
    the bounds' four sides seen the same way; ``nearest``, from the vehicle alone (no position): the goal, the
    five zones of nearest edge and the bounds' sides, the same size whatever the number of zones."""
    action_search: int = 0
    """Turns, evenly spread over the range, at which the critic is evaluated in each actor update; where the
    best beats the actor's own action clearly, a pull to it joins the actor's loss (:mod:`nogo.rl.action_search`: it
    lets the actor leave the wrong side of a zone). 0: the plain algorithm; not used by SAC."""
    policy_delay: int | None = None
    """Critic updates per actor update (and per update of the target networks); None: the algorithm's own
    (DDPG 1, TD3 2); not used by SAC."""
    n_eval_starts: int = 64
    """General agent: random starts used for evaluation (fixed by the seed); any-layout agent: layouts of the
    tuning stream (``random_layouts(n, seed)``, never trained on), four starts on each."""
    eval_critic_search: int = 0
    """Evaluations roll out with this critic search (:attr:`nogo.planners.agent.AgentConfig.critic_search`: the
    turn the critic values most among the actor's and that many evenly spread ones), so that the policy kept
    at the end of the budget is the best at planning that way; 0: the actor alone."""
    max_steps: int | None = None
    """Episode length in training; None takes the scenario's (24; a general agent uses 2 x that)."""
    reward: RewardConfig | None = None
    """Training reward; None: the paper's weights plus a goal bonus w1 / (1 - gamma), a penalty of half that
    for entering a zone, leaving the bounds or running out of steps, all scaled by (1 - gamma) / w1."""

    def __post_init__(self) -> None:  # noqa: C901 (one check a field)
        if self.agent not in AGENT_KINDS:
            raise NogoError(f"agent must be one of {AGENT_KINDS}, got {self.agent!r}")
        if self.algo not in ALGOS:
            raise NogoError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        check_observation(self.observation)
        if self.noise not in ("gaussian", "ou"):
            raise NogoError(f"noise must be 'gaussian' or 'ou', got {self.noise!r}")
        for name, (low, high) in WHOLE_LIMITS.items():
            check_whole(name, getattr(self, name), low=low, high=high)
        for name in ("restart_after", "patience"):
            if getattr(self, name) is not None:
                check_whole(name, getattr(self, name), high=MAX_STEPS)
        check_number("noise_deg", self.noise_deg, 0.0, 180.0, low_open=False)
        check_number("learning_rate", self.learning_rate, 0.0, 1.0)
        check_number("tau", self.tau, 0.0, 1.0)
        if not isinstance(self.net_arch, (tuple, list)) or not 1 <= len(self.net_arch) <= MAX_LAYERS:
            raise NogoError(f"net_arch must be 1 to {MAX_LAYERS} layer widths, got {self.net_arch!r}")
        for width in self.net_arch:
            check_whole("net_arch", width, high=MAX_WIDTH)
        for name in ("near_zones", "random_headings", "auto_headings", "retry_failures"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0 <= value <= 1):
                raise NogoError(f"{name} must be a share in [0, 1], got {value!r}")
        if self.random_headings + self.auto_headings > 1:
            raise NogoError(f"random_headings + auto_headings must be at most 1, got {self.random_headings!r} + "
                            f"{self.auto_headings!r}")
        for name in ("random_headings", "auto_headings", "retry_failures"):
            if getattr(self, name) > 0 and self.agent != "general" and not (name == "retry_failures"
                                                                              and self.agent == "any-layout"):
                raise NogoError(f"{name} applies to a general agent (random starts); a specialised agent "
                                "starts from the scenario's start with its start_heading")
        if self.agent == "any-layout" and self.observation != "nearest":
            raise NogoError(f"an any-layout agent observes 'nearest' (the same inputs whatever the layout), got "
                            f"observation {self.observation!r}")
        check_critic_search(self.action_search, "action_search")
        if self.action_search and self.algo == "sac":
            raise NogoError("action_search applies to ddpg and td3 (a deterministic actor), not sac")
        check_critic_search(self.eval_critic_search, "eval_critic_search")
        if self.eval_critic_search and self.algo == "sac":
            raise NogoError("eval_critic_search applies to ddpg and td3 (a critic of the turn), not sac")
        if self.policy_delay is not None:
            check_whole("policy_delay", self.policy_delay)
            if self.algo == "sac":
                raise NogoError("policy_delay applies to ddpg and td3, not sac")
        check_number("gamma", self.gamma, 0.0, 1.0)
        if self.gamma == 1.0:
            raise NogoError("gamma must lie in (0, 1), got 1.0")
        check_number("until_success", self.until_success, 0.0, 1.0, low_open=False)
        if self.until_reward is not None:
            check_number("until_reward", self.until_reward, -math.inf, math.inf)
        if self.until_travel_time is not None:
            check_number("until_travel_time", self.until_travel_time)
        if self.until_steps_over_optimum is not None:
            check_whole("until_steps_over_optimum", self.until_steps_over_optimum, low=0)
        check_steps(self.max_steps, "max_steps")

    @property
    def has_rule(self) -> bool:
        """Whether a stopping rule is set (else training runs its budget)."""
        return any(v is not None for v in (self.until_reward, self.until_travel_time, self.until_steps_over_optimum))

    @property
    def training_reward(self) -> RewardConfig:
        """The reward the learner sees."""
        if self.reward is not None:
            return self.reward
        base = RewardConfig()
        bonus = base.w1 / (1 - self.gamma)
        return replace(base, goal_bonus=bonus, failure_penalty=bonus / 2, timeout_penalty=bonus / 2,
                       scale=(1 - self.gamma) / base.w1)


SPECIALISED_STAGE1 = TrainConfig(agent="specialised", noise_deg=5.0, until_steps_over_optimum=0, budget_steps=60_000,
                                 observation="zones")
"""A new specialised agent: the paper's first stage, 5 degrees of noise until success at the step vehicle's
proven optimum; the steps decide, not a return (a shorter path earns less return here)."""

GENERAL = TrainConfig(agent="general", noise_deg=5.0, until_reward=None, until_travel_time=None,
                      budget_steps=150_000, learning_rate=5e-4, near_zones=0.8, observation="zones",
                      auto_headings=0.3)
"""A new general agent: a fixed budget (the paper gives no threshold), 80 % of the starts in a ring round a
random zone where starting headed into it is hardest, 30 % headed along the exact path's first leg."""


def specialised_stage2(stage1: TrainConfig) -> TrainConfig:
    """The paper's second stage of a specialised agent, from the first stage's config: smaller noise until
    success in the step vehicle's fewest steps (the paper stops at 5.5 s, 22 steps, but 21 is the proven
    optimum from its start). The paper's 18,000 is 1.48 times what the exact optimal path itself earns in this
    environment (12,194, see ``nogo.rl.rollout.reference_return``), so it cannot be the rule here."""
    return replace(stage1, noise_deg=1.0, until_reward=None, until_travel_time=None, until_steps_over_optimum=0,
                   budget_steps=60_000, learning_rate=3e-4, eval_every=1000)


ZONES_SETTINGS: dict[str, Any] = {"action_search": 9, "auto_headings": 0.0}
"""What a general agent among several zones changes in :data:`GENERAL`: the action search in its actor
update, against the starts headed into a zone where the actor turned at the limit the wrong way."""


HEADINGS_SETTINGS: dict[str, Any] = {"random_headings": 1.0, "action_search": 9, "retry_failures": 0.3,
                                     "policy_delay": 2, "eval_critic_search": 9, "n_eval_starts": 256}
"""What a heading-general agent (one for any start heading) changes in the general preset: random start
headings, the action search, a retry of failures, a policy delay and evaluations with the critic search."""


ANY_LAYOUT = replace(GENERAL, agent="any-layout", observation="nearest", auto_headings=0.0, near_zones=0.5,
                     action_search=9, net_arch=(128, 128), n_envs=16, env_steps_per_update=4,
                     budget_steps=600_000, buffer_size=500_000,
                     eval_every=10_000, learning_starts=5_000)
"""A new any-layout agent: the general preset on a new random layout each episode, half its starts in the ring
round a zone, the action search, wider networks, and a budget meant to fit 20 minutes on one core here."""


def general_preset(scenario: Scenario | None = None) -> TrainConfig:
    """:data:`GENERAL`, with :data:`ZONES_SETTINGS` where ``scenario`` has several zones."""
    if scenario is not None and len(scenario.zones) > 1:
        return replace(GENERAL, **ZONES_SETTINGS)
    return GENERAL


HEADING_GENERAL_BUDGET = 60_000
"""Environment steps of a new heading-general agent: the reproduction's."""
PRESETS = ("specialised", "general", "heading-general", "any-layout")
"""The presets of a new agent: one per kind of agent, and the general one trained from random start headings
(its kind ``general``, with :data:`HEADINGS_SETTINGS`)."""


def new_agent_config(agent: str = "specialised", scenario: Scenario | None = None, **changes: Any) -> TrainConfig:
    """The preset ``agent`` of a new agent (:data:`PRESETS`; a general one: :func:`general_preset` of
    ``scenario``) with ``changes`` applied (a change given wins over the preset: a ``random_headings`` share
    given takes what it needs from the preset's ``auto_headings``)."""
    if agent not in PRESETS:
        raise NogoError(f"agent must be one of {PRESETS}, got {agent!r}")
    if agent == "heading-general":
        general = general_preset(scenario)
        preset = replace(general, budget_steps=HEADING_GENERAL_BUDGET, **HEADINGS_SETTINGS,
                         auto_headings=min(general.auto_headings, 1.0 - HEADINGS_SETTINGS["random_headings"]))
    elif agent == "any-layout":
        preset = ANY_LAYOUT
    else:
        preset = SPECIALISED_STAGE1 if agent == "specialised" else general_preset(scenario)
    share = changes.get("random_headings")
    if "auto_headings" not in changes and isinstance(share, (int, float)) and 0 <= share <= 1:
        preset = replace(preset, auto_headings=min(preset.auto_headings, 1.0 - share))
    return replace(preset, **changes)


def next_stage_config(stages: list[Any], **changes: Any) -> TrainConfig:
    """The config a resumed agent continues with (``stages``: its :class:`nogo.rl.records.Stage` records).
    After an interruption: the interrupted stage's own settings, with the steps it had left. After a
    specialised agent's first stage: :func:`specialised_stage2`. Else (a general or any-layout agent, or later
    stages): the last stage's settings, a new budget of the same size."""
    if not stages:
        raise NogoError("the agent has no training stage to continue")
    last = stages[-1]
    if last.stopped == "interrupted":
        done = last.env_steps_all_attempts or last.env_steps
        left = max(last.config.budget_steps - done, 1)
        config = replace(last.config, budget_steps=left)
    elif last.config.agent == "specialised" and len(stages) == 1:
        config = specialised_stage2(last.config)
    else:
        config = last.config
    return replace(config, **changes)


def algorithm_class(name: str):
    """The Stable-Baselines3 class of algorithm ``name`` (imports SB3)."""
    if name not in ALGOS:
        raise NogoError(f"unknown algorithm {name!r}; known: {', '.join(ALGOS)}")
    if name == "sac":
        from stable_baselines3 import SAC  # heavy and optional: only when an agent is trained or loaded
        return SAC
    from nogo.rl import action_search  # heavy (SB3, torch): only when an agent is trained or loaded
    return {"ddpg": action_search.SearchDDPG, "td3": action_search.SearchTD3}[name]
