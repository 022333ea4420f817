"""Saved agents: an SB3 zip with ``nogo.json`` inside (scenario, reward, training config, observation layout,
nogo version, training history), and the replay buffer beside it (``NAME.buffer.pkl``) so training can resume."""

from __future__ import annotations

import dataclasses
import functools
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nogo.errors import NogoError
from nogo.result import jsonable
from nogo.rl.config import Stage, TrainConfig, algorithm_class, config_from_dict
from nogo.rl.observation import LAYOUTS
from nogo.rl.policy import NumpyPolicy
from nogo.scenario import Scenario, scenario_from_dict
from nogo.vehicles.step import OBSERVATION_LAYOUT
from nogo.version import __version__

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
    stages: list[Stage] = field(default_factory=list)
    """One record per training run: its settings, steps, seconds, why it stopped, its evaluations."""

    @functools.cached_property
    def scenario_(self) -> Scenario:
        """The scenario it was trained on, parsed once (planning checks it against every call's scenario)."""
        return scenario_from_dict(self.scenario)

    @property
    def train_config(self) -> TrainConfig:
        return config_from_dict(self.config)

    @property
    def algo(self) -> str:
        return str(self.config["algo"])

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["stages"] = [st.to_dict() for st in self.stages]
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> AgentInfo:
        d = dict(data)
        d["stages"] = [Stage.from_dict(st if "config" in st else _legacy_stage(st, d["config"]))
                       for st in d.get("stages", [])]
        info = cls(**d)
        _ = info.train_config, info.scenario_  # checks the config (an unknown algo, a missing field) now
        return info


def _legacy_stage(stage: dict[str, Any], config: dict[str, Any]) -> dict[str, Any]:
    """A stage record of a nogo 0.1 agent file (settings spread over the record) in the current layout."""
    settings = ("noise_deg", "noise", "until_reward", "until_success", "until_travel_time")
    keep = ("stopped", "env_steps", "wall_seconds", "reference_return", "reference_steps",
            "env_steps_all_attempts", "wall_seconds_all_attempts")
    out = {k: stage[k] for k in keep if k in stage}
    out["config"] = dict(config, **{k: stage[k] for k in settings if k in stage})

    def evaluation(e):
        return None if e is None else {"mean_return": e["return"], "success": e["success"],
                                       "travel_time": e["travel_time"], "env_steps": e.get("env_steps", 0)}
    out["evaluations"] = [evaluation(e) for e in stage.get("evaluations", [])]
    out["restored_best"] = evaluation(stage.get("restored_best"))
    out["attempts"] = stage.get("attempts", [])
    return out


def make_info(scenario: Scenario, config: TrainConfig) -> AgentInfo:
    cfg = dataclasses.asdict(config)
    return AgentInfo(scenario.to_dict(), cfg, dataclasses.asdict(config.training_reward),
                     observation_layout=LAYOUTS[config.observation], nogo_version=__version__)


@dataclass
class Agent:
    """A trained policy with its info; ``policy`` is the deterministic numpy actor used for planning."""

    model: Any
    info: AgentInfo
    path: Path | None = None

    @property
    def policy(self) -> NumpyPolicy:
        """The actor in float64 (:meth:`searching` with 0)."""
        return self.searching(0)

    def searching(self, critic_search: int) -> NumpyPolicy:
        """The policy in float64 that takes, at each step, the turn its critic values most among the actor's
        and ``critic_search`` evenly spread ones (0: the actor alone; :class:`NumpyPolicy`). Read from the
        model once per training step count (planning with the same agent again does not convert it again;
        training on reads it afresh)."""
        key = (getattr(self.model, "num_timesteps", None), critic_search)
        cache = self.__dict__.setdefault("_policies", {})
        if key not in cache:
            cache[key] = NumpyPolicy.from_sb3(self.model, self.info.train_config.observation, critic_search)
        return cache[key]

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
        z.writestr(META_NAME, json.dumps(jsonable(agent.info.to_dict()), indent=1))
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
            return AgentInfo.from_dict(json.loads(z.read(META_NAME).decode("utf-8")))
    except NogoError as exc:
        raise NogoError(f"{str(path)!r} is not a readable nogo agent ({exc})") from None
    except (zipfile.BadZipFile, json.JSONDecodeError, UnicodeDecodeError, TypeError, KeyError, ValueError,
            AttributeError, OSError) as exc:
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
    algo = algorithm_class(info.algo)
    try:
        model = algo.load(str(path), env=env, device="cpu")
    except Exception as exc:  # SB3 raises many kinds on a damaged zip
        raise NogoError(f"{str(path)!r}: cannot load the networks ({type(exc).__name__}: {exc})") from None
    return Agent(model, info, Path(path))
