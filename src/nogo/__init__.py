"""nogo: plan a vehicle's path around circular no-go zones, and compare RL and optimal control doing it."""

from nogo.errors import NogoError, ScenarioError
from nogo.planners import exact_length, exact_lengths, make_planner, plan, plan_many
from nogo.planners.base import METHODS
from nogo.result import Plan, Verdict, judge_path, judge_plan
from nogo.scenario import Scenario, Zone, builtin_scenario, load_scenario, scenario_from_dict
from nogo.version import __version__

__all__ = [
    "METHODS", "NogoError", "Plan", "Scenario", "ScenarioError", "Verdict", "Zone", "__version__",
    "builtin_scenario", "exact_length", "exact_lengths", "judge_path", "judge_plan", "load_scenario",
    "make_planner", "plan", "plan_many", "scenario_from_dict"
]
