"""Vehicles: what drives a plan, and the optimum each is held to."""
