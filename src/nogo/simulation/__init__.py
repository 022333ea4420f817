"""Closed-loop simulation: the vehicle step by step against zones that move and appear, each planner seeing
only what is known by then and charged its wall-clock compute against the control period."""

from nogo.simulation.loop import Run, SimulationConfig, simulate

__all__ = ["Run", "SimulationConfig", "simulate"]
