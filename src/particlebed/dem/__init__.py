"""Discrete element packing: cohesive Hertz spheres poured into a box (numba kernels)."""

from particlebed.dem.config import PackingConfig
from particlebed.dem.engine import Packing, PourResult, PourSimulation, pour

__all__ = ["Packing", "PackingConfig", "PourResult", "PourSimulation", "pour"]
