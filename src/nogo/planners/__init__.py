"""Planners: the protocol and registry (:mod:`nogo.planners.base`), the exact planner, and the calls that run
any registered method and judge its result (:func:`plan`, :func:`plan_many`)."""

from nogo.planners.base import METHODS, Method, Planner, make_planner, method, plan, plan_many
from nogo.planners.exact import ExactConfig, ExactPlanner, exact_length, exact_lengths

__all__ = [
    "METHODS", "ExactConfig", "ExactPlanner", "Method", "Planner", "exact_length", "exact_lengths",
    "make_planner", "method", "plan", "plan_many"
]
