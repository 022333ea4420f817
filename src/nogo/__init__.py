"""nogo: plan a vehicle's path around circular no-go zones, and compare RL and optimal control doing it."""

from nogo.errors import NogoError, ScenarioError
from nogo.plan import Plan, judge_path, judge_plan
from nogo.planners import exact_length, exact_lengths, make_planner, plan
from nogo.scenario import Scenario, Zone, builtin_scenario, load_scenario, scenario_from_dict

__version__ = "0.1.0"

__all__ = ["NogoError", "ScenarioError", "Plan", "judge_path", "judge_plan", "plan", "make_planner",
           "exact_length", "exact_lengths", "Scenario", "Zone", "builtin_scenario", "load_scenario",
           "scenario_from_dict", "__version__"]
