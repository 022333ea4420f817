"""Saved agents: an SB3 zip with ``nogo.json`` inside (scenario, reward, training config, observation layout,
nogo version, training history), and the replay buffer beside it (``NAME.buffer.pkl``) so training can resume."""

from __future__ import annotations

import dataclasses
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nogo.envs.reward import RewardConfig
from nogo.errors import NogoError
from nogo.rl.config import TrainConfig
from nogo.rl.vec_env import OBSERVATION_LAYOUT
from nogo.scenario import Scenario, scenario_from_dict

META_NAME = "nogo.json"
CHECKED_FIELDS = ("goal", "goal_radius", "speed", "dt", "bounds", "zones", "max_turn")
"""Scenario fields an agent must share with the scenario it plans in (start and heading may differ: the
policy observes them)."""


@dataclass
class AgentInfo:
    """What a saved agent carries besides its networks."""

    scenario: dict[str, Any]
    config: dict[str, Any]
    reward: dict[str, Any]
    observation_layout: str = OBSERVATION_LAYOUT
    nogo_version: str = ""
    env_steps: int = 0
    stages: list[dict[str, Any]] = field(default_factory=list)
    """One entry per training run: noise, stopping rule, steps, seconds, why it stopped, last evaluation."""

    @property
    def scenario_(self) -> Scenario:
        return scenario_from_dict(self.scenario)

    @property
    def train_config(self) -> TrainConfig:
        cfg = dict(self.config)
        cfg["net_arch"] = tuple(cfg["net_arch"])
        cfg["reward"] = RewardConfig(**_reward_fields(cfg["reward"])) if cfg.get("reward") else None
        return TrainConfig(**cfg)


def _reward_fields(d: dict) -> dict:
    d = dict(d)
    d["covariance"] = tuple(tuple(row) for row in d["covariance"])
    return d


def make_info(scenario: Scenario, config: TrainConfig) -> AgentInfo:
    from nogo import __version__
    cfg = dataclasses.asdict(config)
    return AgentInfo(scenario.to_dict(), cfg, dataclasses.asdict(config.training_reward),
                     nogo_version=__version__)


@dataclass
class Agent:
    """A trained policy with its info; ``policy`` is the deterministic numpy actor used for planning."""

    model: Any
    info: AgentInfo
    path: Path | None = None

    @property
    def policy(self):
        from nogo.rl.rollout import NumpyPolicy
        return NumpyPolicy.from_sb3(self.model)

    @property
    def scenario(self) -> Scenario:
        return self.info.scenario_


def buffer_path(path: Path) -> Path:
    return path.with_name(path.stem + ".buffer.pkl")


def save_agent(agent: Agent, path: str | Path, with_buffer: bool = True) -> Path:
    """Write the agent (and its replay buffer) to ``path`` (a ``.zip``)."""
    path = Path(path)
    if path.suffix != ".zip":
        path = path.with_suffix(".zip")
    path.parent.mkdir(parents=True, exist_ok=True)
    agent.model.save(path)
    with zipfile.ZipFile(path, "a") as z:
        z.writestr(META_NAME, json.dumps(dataclasses.asdict(agent.info), indent=1))
    if with_buffer and getattr(agent.model, "replay_buffer", None) is not None:
        agent.model.save_replay_buffer(buffer_path(path))
    agent.path = path
    return path


def read_info(path: str | Path) -> AgentInfo:
    """The info of a saved agent, with a clear error for a missing or corrupt file."""
    path = Path(path)
    if not path.is_file():
        raise NogoError(f"agent file {str(path)!r} not found")
    try:
        with zipfile.ZipFile(path) as z:
            if META_NAME not in z.namelist():
                raise NogoError(f"{str(path)!r} is not a nogo agent (no {META_NAME} inside)")
            return AgentInfo(**json.loads(z.read(META_NAME)))
    except (zipfile.BadZipFile, json.JSONDecodeError, TypeError, OSError) as exc:
        raise NogoError(f"{str(path)!r} is not a readable nogo agent ({type(exc).__name__}: {exc})") from None


def check_scenario(info: AgentInfo, scenario: Scenario) -> None:
    """Refuse an agent trained on a scenario that differs from ``scenario`` in what the policy depends on."""
    trained = info.scenario_
    diff = [f for f in CHECKED_FIELDS if getattr(trained, f) != getattr(scenario, f)]
    if diff:
        raise NogoError(f"the agent was trained on scenario {trained.name!r}, which differs in "
                        f"{', '.join(diff)}; pass force=True (CLI: --force) to use it anyway")


def load_agent(path: str | Path, scenario: Scenario | None = None, force: bool = False, env=None) -> Agent:
    """Load an agent; with ``scenario``, check it matches (unless ``force``); ``env`` to resume training."""
    info = read_info(path)
    if scenario is not None and not force:
        check_scenario(info, scenario)
    from nogo.rl.train import algorithm_class
    algo = algorithm_class(info.config["algo"])
    try:
        model = algo.load(str(path), env=env, device="cpu")
    except Exception as exc:  # SB3 raises many kinds on a damaged zip
        raise NogoError(f"{str(path)!r}: cannot load the networks ({type(exc).__name__}: {exc})") from None
    return Agent(model, info, Path(path))
