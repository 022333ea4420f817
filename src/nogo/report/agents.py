"""The reproduction's agents: its training budgets, and the agents trained (two at a time) or reused."""

from __future__ import annotations

import dataclasses
import os
import shutil
from concurrent.futures import as_completed
from dataclasses import dataclass
from pathlib import Path

from nogo.errors import NogoError
from nogo.processes import stop_workers, worker_pool
from nogo.rl.agent import AgentInfo, buffer_path, load_agent, read_info
from nogo.rl.config import HEADING_GENERAL_BUDGET, HEADINGS_SETTINGS, TrainConfig, new_agent_config
from nogo.rl.files import is_pickled
from nogo.scenario import Scenario


@dataclass(frozen=True)
class Budgets:
    """Training budgets (environment steps) and the map grid of one reproduction."""

    stage1: int = 60_000
    """Environment steps of the specialised agent's first stage (5 degrees of noise); quick: 60,000."""
    stage2: int = 40_000
    """... of its second stage (1 degree); quick: 40,000."""
    general: int = 80_000
    """... of the general agent; quick: 80,000."""
    heading_general: int = HEADING_GENERAL_BUDGET
    """... of the heading-general agent (:data:`nogo.rl.config.HEADINGS_SETTINGS`); quick: 60,000."""
    spacing: float = 20.0
    """Spacing of the map grid (the paper's 20: 51 x 51 starts over [-500, 500]^2)."""
    headings: int = 16
    """Start headings 2 pi k / n of the heading-general agent's maps (trained with the general agent's
    budget), each against the step vehicle's feasible set at that heading."""
    critic_search: int = HEADINGS_SETTINGS["eval_critic_search"]
    """Turns of the critic search (:attr:`nogo.planners.agent.AgentConfig.critic_search`) the heading-general
    agent is mapped with as well as by its actor alone (the search its training evaluated with); 0: not."""

    @classmethod
    def quick(cls) -> Budgets:
        return cls()

    @classmethod
    def full(cls) -> Budgets:
        return cls(stage1=200_000, stage2=100_000, general=400_000, heading_general=400_000)


# ---- agents ---------------------------------------------------------------------------------------------


def _trained(path: Path) -> bool:
    """Whether ``path`` holds an agent whose training ran to its end (not a Ctrl-C checkpoint, nor a file cut
    short while it was written)."""
    try:
        return path.is_file() and read_info(path).stages[-1].stopped != "interrupted"
    except NogoError:
        return False


def _train_side_by_side(jobs: list[tuple]) -> None:
    """Each job on a core of this machine (the agents are files here, whatever runs the maps); one core: in
    turn. A Ctrl-C (or an error) in one stops the rest: a job not started does not start, a running one saves
    its checkpoint before the interruption goes on."""
    if (os.cpu_count() or 1) < 2:
        for job in jobs:
            _train_agent(job)
        return
    pool = worker_pool(2, interruptible=True)  # Ctrl-C reaches the trainings: each saves its checkpoint
    try:
        for fut in as_completed([pool.submit(_train_agent, job) for job in jobs]):
            fut.result()
    except BaseException:
        stop_workers(pool, interrupt=True)
        raise
    pool.shutdown()


def _interrupted(agent) -> None:
    """Stop the reproduction where a training was interrupted (train and resume save a checkpoint, then return)."""
    if agent.info.stages[-1].stopped == "interrupted":
        raise KeyboardInterrupt


def _train_agent(job: tuple) -> None:
    """One agent of the reproduction, saved where ``paths`` say: the specialised agent's two stages (stage 1
    kept beside it for Fig. 3), the general agent, or the heading-general one (random start headings)."""
    import torch  # heavy: only when training

    from nogo.rl.train import resume, train  # imports Stable-Baselines3: only when training
    torch.set_num_threads(1)  # two trainings side by side, one core each
    kind, s, b, paths = job
    if kind in ("general", "general_headings"):
        _interrupted(train(s, agent_config(kind, s, b), paths[kind], overwrite=True))
        return
    paths["specialised"].unlink(missing_ok=True)  # stage 2 of an earlier run must not count as done
    _interrupted(train(s, agent_config("specialised", s, b), paths["specialised_stage1"], overwrite=True))
    for part in (Path, buffer_path):
        shutil.copy(part(paths["specialised_stage1"]), part(paths["specialised"]))
    _interrupted(resume(paths["specialised"], budget_steps=b.stage2))


def agent_config(kind: str, s: Scenario, b: Budgets) -> TrainConfig:
    """The first training stage of the reproduction's agent ``kind`` (``specialised``, whose second stage
    :func:`nogo.rl.train.resume` derives from it; ``general``; ``general_headings``)."""
    if kind == "specialised":
        return new_agent_config("specialised", budget_steps=b.stage1)
    if kind == "general":
        return new_agent_config("general", s, budget_steps=b.general)
    return new_agent_config("heading-general", s, budget_steps=b.heading_general)


def _changed_settings(s: Scenario, b: Budgets, infos: dict[str, AgentInfo]) -> list[str]:
    """The agents (by file name, with their :func:`~nogo.rl.agent.read_info`) whose first stage was trained
    with other settings than the reproduction's now (a seed moved on by a restart aside), each with the fields
    that differ: e.g. agents of an older preset or of the other budget (``--quick`` / ``--full``)."""
    changed = []
    for name, info in infos.items():
        kind = "specialised" if name.startswith("specialised") else name
        wanted, had = agent_config(kind, s, b), info.stages[0].config
        fields = [f.name for f in dataclasses.fields(TrainConfig)
                  if f.name != "seed" and getattr(had, f.name) != getattr(wanted, f.name)]
        if fields:
            changed.append(f"{name} ({', '.join(fields)})")
    return changed


def train_agents(s: Scenario, out: Path, b: Budgets, retrain: bool, log) -> tuple[dict, dict]:
    folder = out / "agents"
    paths = {k: folder / f"{k}.zip" for k in ("specialised_stage1", "specialised", "general", "general_headings")}
    changed = []
    trained = all(_trained(p) for p in paths.values())
    if trained and not retrain:
        infos = {k: read_info(p) for k, p in paths.items()}
        for info in infos.values():
            if info.scenario_.to_dict() != s.to_dict():
                raise NogoError(f"{folder}/ holds agents trained on scenario {info.scenario_.name!r}, not on "
                                f"{s.name!r}: use another --out, or --retrain to replace them (and the maps)")
        changed = _changed_settings(s, b, infos) + [f"{k} (the older pickled layout)" for k, p in paths.items()
                                                    if is_pickled(p)]
    if changed:
        log(f"the agents in {folder}/ were trained with other settings than this reproduction's: "
            f"{'; '.join(changed)}: training them again")
    if retrain or not trained or changed:
        shutil.rmtree(out / "maps", ignore_errors=True)  # maps of the old agents would be stale
        log("training the specialised agent (stage 1, then stage 2 with smaller noise), the general agent and "
            "the heading-general agent (random start headings), two at a time ...")
        _train_side_by_side([("specialised", s, b, paths), ("general", s, b, paths),
                             ("general_headings", s, b, paths)])
    else:
        log(f"reusing the agents in {folder}/ (--retrain to train them again)")
    agents = {k: load_agent(p, s) for k, p in paths.items()}
    training = {k: {"stages": [{"stopped": st.stopped, "env_steps": st.env_steps, "wall_seconds": st.wall_seconds,
                                "noise_deg": st.config.noise_deg} for st in a.info.stages],
                    "wall_seconds": sum(st.wall_seconds for st in a.info.stages),
                    "env_steps": a.info.env_steps, "observation": a.info.train_config.observation,
                    "action_search": a.info.train_config.action_search,
                    "net_arch": list(a.info.train_config.net_arch)} for k, a in agents.items()}
    return agents, training
