"""The pseudo-spectral optimal-control planner (the paper's section "Pseudo-spectral Method")."""

from nogo.planners.ps.lgl import interpolation_matrix, lgl_diff_matrix, lgl_nodes, lgl_weights
from nogo.planners.ps.planner import PSConfig, PSPlanner

__all__ = ["PSPlanner", "PSConfig", "lgl_nodes", "lgl_weights", "lgl_diff_matrix", "interpolation_matrix"]
