"""The pseudo-spectral optimal-control planner (the paper's section "Pseudo-spectral Method").

``lgl`` (nodes, weights, differentiation) and ``config`` are plain numpy; ``transcription``, ``planner`` and
``guess`` need CasADi, so this package imports none of them: ``from nogo.planners.ps.planner import PSPlanner``.
"""

from nogo.planners.ps.config import PSConfig
from nogo.planners.ps.lgl import interpolation_matrix, lgl_diff_matrix, lgl_nodes, lgl_weights

__all__ = ["PSConfig", "interpolation_matrix", "lgl_diff_matrix", "lgl_nodes", "lgl_weights"]
