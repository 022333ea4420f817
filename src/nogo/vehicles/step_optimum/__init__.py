"""The step vehicle's optimum: from each start and heading, is the goal's neighbourhood reachable at all, and in
how few steps, each answer with a certificate (a judged path, or a proof).

The derivation: the docs site, `derivations/step-reference.md`."""

from nogo.vehicles.step_optimum.bounds import heading_steps_bound, steps_lower_bound
from nogo.vehicles.step_optimum.config import AT_GOAL_DETAILS, CLASSES, PROOFS, StepOptimumConfig
from nogo.vehicles.step_optimum.search import StepOptimum

__all__ = ["AT_GOAL_DETAILS", "CLASSES", "PROOFS", "StepOptimum", "StepOptimumConfig", "heading_steps_bound",
           "steps_lower_bound"]
