"""The reproduction as data: one row per experiment (a method with its options, the agent it plans with, its
map and figures, the paper's value), read by the pipeline and by the renderer. A registered planner appears
in ``nogo reproduce`` with one :func:`add_experiment` (or one row below)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from nogo.planners.base import method as registered
from nogo.rl.config import HEADINGS_SETTINGS
from nogo.scenario import AUTO_HEADING, Scenario

AGENTS = ("specialised_stage1", "specialised", "general", "general_headings")
"""The agents a reproduction trains (``agents/<name>.zip``)."""
GIVEN_AGENTS = ("any_layout",)
"""Agents a reproduction is given, not trained (``nogo reproduce --any-layout FILE``): their rows appear only
then."""
SECTIONS = ("maps", "turn-limited")
"""Report sections a feasibility figure can go to: the feasibility maps, or the turn-limited vehicle's."""


@dataclass(frozen=True)
class Experiment:
    """One method of the comparison: a row of the table, a path in the overlay, a map and its figures."""

    label: str
    """Its row of the table and its name in the overlay."""
    method: str
    options: dict[str, Any] = field(default_factory=dict)
    """Planner options (without the agent)."""
    agent: str | None = None
    """The reproduction's agent it plans with (one of :data:`AGENTS`), passed as the ``agent`` option."""
    heading: str | None = None
    """The start heading rule of its row and map: None, the scenario's; ``"auto"``, the smart heading."""
    map: str | None = None
    """Its map folder (``maps/<map>/``); None: no map."""
    figure: str | None = None
    """Key of its feasibility figure (the paper's figure names where it has one); None: none."""
    plot: str = "feasibility"
    """What its figure draws: ``feasibility`` (the starts it reaches) or ``classes`` (the step optimum's
    feasible, infeasible and unknown starts)."""
    gap_figure: bool = True
    """A figure of its gap over the grid beside its figure (none where the gap is 0 by definition)."""
    section: str = "maps"
    """The report section of its feasibility figure (:data:`SECTIONS`)."""
    in_table: bool = True
    """A row of the comparison table (False: a map that a summary reads)."""
    needs_turn: bool = False
    """Only where the turn-limited planners apply (every zone at least as wide as the turn)."""
    paper: str = ""
    """The paper's own figure for it, shown on the paper's scenario."""

    def __post_init__(self) -> None:
        registered(self.method)  # an unknown method is refused when the table is made
        if self.section not in SECTIONS:
            raise ValueError(f"experiment {self.label!r}: section must be one of {SECTIONS}")
        if self.agent is not None and self.agent not in AGENTS + GIVEN_AGENTS:
            raise ValueError(f"experiment {self.label!r}: agent must be one of {AGENTS + GIVEN_AGENTS}")

    @property
    def rollout(self) -> bool:
        return registered(self.method).stops_at_goal

    def planner_options(self, agents: dict) -> dict[str, Any]:
        """Its options with the trained agent (a loaded one, or its file) where it plans with one."""
        return dict(self.options) | ({"agent": agents[self.agent]} if self.agent else {})

    def applies(self, s: Scenario) -> bool:
        return not self.needs_turn or turn_limited_possible(s)


def is_paper(s: Scenario) -> bool:
    """Whether ``s`` is the paper's scenario (whatever its name)."""
    return replace(s, name="paper") == Scenario()


def turn_limited_possible(s: Scenario) -> bool:
    """Whether the turn-limited planners apply: every zone at least as wide as the turn radius."""
    return all(z.radius >= s.turning_radius for z in s.zones)


SMART = " (smart heading)"
"""What the table adds to a step-vehicle planner's label for its row with ``start_heading = "auto"``."""
NO_ORACLE = " (no oracle)"
"""What the table adds to a PS row's label where PS takes nothing from the exact planner (``oracle="none"``)."""
PS_FIXED, PS_MAX = "PS fixed speed", "PS max speed"
"""The rows Fig. 9 draws side by side."""
STEP_MAP = "vehicle"
"""The step optimum's map: the feasible set every rollout's share is counted against."""
HEADINGS_GOAL, HEADINGS_GOAL_CRITIC = "ddpg_headings_goal", "ddpg_headings_goal_critic"
"""The heading-general agent's maps at the goal heading, by its actor alone and with the critic search."""
CRITIC_SEARCH = HEADINGS_SETTINGS["eval_critic_search"]

EXPERIMENTS: list[Experiment] = [
    Experiment("DDPG specialised", "ddpg", agent="specialised", map="ddpg_specialised",
               figure="fig5_feasible_specialised", paper="DDPG 5.5 s (22 steps)"),
    Experiment("DDPG general", "ddpg", agent="general", map="ddpg_general", figure="fig6_feasible_general"),
    Experiment("DDPG heading-general", "ddpg", agent="general_headings", map=HEADINGS_GOAL),
    Experiment("DDPG heading-general (critic search)", "ddpg", {"critic_search": CRITIC_SEARCH},
               agent="general_headings", map=HEADINGS_GOAL_CRITIC, in_table=False),
    Experiment("DDPG any-layout", "ddpg", agent="any_layout", map="ddpg_any_layout",
               figure="feasible_any_layout"),
    Experiment(PS_FIXED, "ps", {"speed": "fixed"}, map="ps_fixed", figure="feasible_ps"),
    Experiment(PS_FIXED + NO_ORACLE, "ps", {"speed": "fixed", "oracle": "none"}, map="ps_fixed_no_oracle",
               figure="feasible_ps_no_oracle", paper="PS 5.54 s, about 8 s compute"),
    Experiment(PS_MAX, "ps", {"speed": "max"}),
    Experiment("DDPG general + PS", "ddpg+ps", agent="general", map="ddpg_ps", figure="feasible_ddpg_ps"),
    Experiment("DDPG general + PS" + NO_ORACLE, "ddpg+ps", {"oracle": "none"}, agent="general",
               map="ddpg_ps_no_oracle", figure="feasible_ddpg_ps_no_oracle"),
    Experiment("exact", "exact", map="exact", figure="feasible_exact", gap_figure=False, paper="5.2675 s"),
    Experiment("PS turn-limited", "ps", {"vehicle": "turn-limited"}, map="ps_turn_limited",
               figure="feasible_ps_turn_limited", section="turn-limited", needs_turn=True),
    Experiment("exact turn-limited", "exact", {"vehicle": "turn-limited"}, map="exact_turn_limited",
               figure="feasible_exact_turn_limited", gap_figure=False, section="turn-limited", needs_turn=True),
    Experiment("pursuit", "pursuit", map="pursuit", figure="feasible_pursuit"),
    Experiment("vehicle optimum", "step-optimum", map=STEP_MAP, figure="vehicle_classes", plot="classes",
               gap_figure=False),
    Experiment("DDPG general" + SMART, "ddpg", agent="general", heading=AUTO_HEADING, map="ddpg_general_auto"),
    Experiment("pursuit" + SMART, "pursuit", heading=AUTO_HEADING, map="pursuit_auto"),
]
"""The comparison, in the table's order."""


def add_experiment(experiment: Experiment) -> None:
    """Add a row to the reproduction (a registered planner, say), replacing one of the same label."""
    EXPERIMENTS[:] = [e for e in EXPERIMENTS if e.label != experiment.label] + [experiment]


def experiments_for(s: Scenario, critic_search: int = CRITIC_SEARCH, given: tuple[str, ...] = ()) -> list[Experiment]:
    """The experiments that apply to ``s`` (the heading-general agent's critic-search map where
    ``critic_search`` turns are asked for, with that many; the rows of the :data:`GIVEN_AGENTS` in ``given``)."""
    out = []
    for e in EXPERIMENTS:
        if not e.applies(s) or (e.agent in GIVEN_AGENTS and e.agent not in given):
            continue
        if e.map == HEADINGS_GOAL_CRITIC:
            if not critic_search:
                continue
            e = Experiment(**{**e.__dict__, "options": {**e.options, "critic_search": critic_search}})
        out.append(e)
    return out
