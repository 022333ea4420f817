"""Saved agents: a zip of ``nogo.json`` (scenario, reward, training config, observation layout, nogo version,
training history) and the learner's tensors (:mod:`nogo.rl.files`), with the replay buffer beside it
(``NAME.buffer.npz``) so training can resume. Nothing in them is code: loading never unpickles, except an agent
of the older pickled layout, and that only when asked to trust it."""

from __future__ import annotations

import dataclasses
import functools
import json
import warnings
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nogo.errors import NogoError
from nogo.result import jsonable
from nogo.rl.config import TrainConfig, algorithm_class
from nogo.rl.files import damaged_buffer, is_pickled, read_buffer, read_learner, write_buffer, write_learner
from nogo.rl.observation import LAYOUTS
from nogo.rl.policy import NumpyPolicy
from nogo.rl.records import Stage, config_from_dict
from nogo.scenario import Scenario, scenario_from_dict
from nogo.vehicles.step import OBSERVATION_LAYOUT
from nogo.version import __version__

META_NAME = "nogo.json"
CHECKED_FIELDS = ("goal", "goal_radius", "speed", "dt", "bounds", "zones", "max_turn")
"""Scenario fields an agent must share with the scenario it plans in (start and heading may differ: the
policy observes them)."""
LAYOUT_FIELDS = ("speed", "dt", "bounds", "max_turn")
"""The fields an any-layout agent must share with the scenario it plans in: the dynamics, and the bounds its
layouts were drawn in (its inputs are scaled by them); the zones and the goal are its to observe."""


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
    return path.with_name(path.stem + ".buffer.npz")


def pickled_buffer_path(path: Path) -> Path:
    """Where the older layout kept the replay buffer (a pickle)."""
    return path.with_name(path.stem + ".buffer.pkl")


def save_agent(agent: Agent, path: str | Path, with_buffer: bool = True) -> Path:
    """Write the agent (and its replay buffer) to ``path`` (a ``.zip``), each file whole or not at all."""
    path = Path(path)
    if path.suffix != ".zip":
        path = path.with_suffix(".zip")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with zipfile.ZipFile(tmp, "w") as z:
        z.writestr(META_NAME, json.dumps(jsonable(agent.info.to_dict()), indent=1))
        write_learner(agent.model, z)
    if with_buffer and getattr(agent.model, "replay_buffer", None) is not None:
        write_buffer(agent.model.replay_buffer, buffer_path(path))
    tmp.replace(path)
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
    """Refuse an agent trained on a scenario that differs from ``scenario`` in what the policy depends on
    (:data:`CHECKED_FIELDS`; an any-layout agent: :data:`LAYOUT_FIELDS`)."""
    trained = info.scenario_
    any_layout = info.config.get("agent") == "any-layout"
    diff = [f for f in (LAYOUT_FIELDS if any_layout else CHECKED_FIELDS)
            if getattr(trained, f) != getattr(scenario, f)]
    if diff:
        what = "layouts of the scenario" if any_layout else "scenario"
        raise NogoError(f"the agent was trained on {what} {trained.name!r}, which differs in "
                        f"{', '.join(diff)}; pass force=True (CLI: --force) to use it anyway")


def load_agent(path: str | Path, scenario: Scenario | None = None, force: bool = False, env=None,
               trust: bool = False) -> Agent:
    """Load an agent; with ``scenario``, check it matches (unless ``force``); ``env`` to resume training.
    An agent of the older pickled layout loads only with ``trust`` (unpickling runs whatever code it holds)."""
    from nogo.rl.model import make_env, make_model  # heavy (SB3, torch): only when an agent is loaded

    path = Path(path)
    info = read_info(path)
    if scenario is not None and not force:
        check_scenario(info, scenario)
    if is_pickled(path):
        return Agent(_load_pickled(path, info, env, trust), info, path)
    config = info.train_config
    model = make_model(config, env if env is not None else make_env(info.scenario_, config, len(info.stages)))
    read_learner(model, path)
    return Agent(model, info, path)


def load_buffer(agent: Agent, path: Path, trust: bool = False) -> None:
    """Fill the agent's replay buffer from the file beside ``path``, if there is one."""
    if buffer_path(path).is_file():
        read_buffer(agent.model.replay_buffer, buffer_path(path))
    elif pickled_buffer_path(path).is_file():
        _refuse_untrusted(pickled_buffer_path(path), trust)
        try:
            agent.model.load_replay_buffer(pickled_buffer_path(path))
        except Exception as exc:  # unpickling raises anything
            raise damaged_buffer(pickled_buffer_path(path), exc) from None


def _load_pickled(path: Path, info: AgentInfo, env, trust: bool):
    _refuse_untrusted(path, trust)
    try:
        return algorithm_class(info.algo).load(str(path), env=env, device="cpu")
    except Exception as exc:  # SB3 raises many kinds on a damaged zip
        raise NogoError(f"{str(path)!r}: cannot load the networks ({type(exc).__name__}: {exc})") from None


def _refuse_untrusted(path: Path, trust: bool) -> None:
    if not trust:
        raise NogoError(f"{str(path)!r} is of the older agent layout, which is pickled: loading it runs any code "
                        "it holds. If you trust where it came from, load it with trust=True (CLI: --trust) or "
                        "convert it once (nogo convert-agent FILE --trust)")
    warnings.warn(f"unpickling {str(path)!r} as asked (trust): it can run code", stacklevel=3)


def convert_agent(path: str | Path, out: str | Path | None = None) -> Path:
    """Save an agent of the older pickled layout (trusted: it is unpickled) in the layout that holds no code,
    at ``out`` or in its place (its pickled buffer then replaced by the arrays)."""
    path = Path(path)
    agent = load_agent(path, trust=True)
    if not is_pickled(path):
        raise NogoError(f"{str(path)!r} already holds no code: nothing to convert")
    load_buffer(agent, path, trust=True)
    written = save_agent(agent, out or path, with_buffer=pickled_buffer_path(path).is_file())
    if written == path:
        pickled_buffer_path(path).unlink(missing_ok=True)
    return written
