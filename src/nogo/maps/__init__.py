"""Feasibility maps: the grid of starts, the runner that plans and judges them, its folders and executors."""
