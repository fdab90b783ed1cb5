"""Thermal network of a whole bed: one node per sphere, one conductance per neighbour pair.

A model of the whole packing beside the FEM cube of ``particlebed.conduction`` (which sees
4-6 D of it): pair conductances from the physics modules (``network/conductances.py``: JKR
neck, gas film across the lens-shaped gap with the jump distance, the spreading in the solid
from the tabulated near-contact problem ``network/inner.py``, the sphere's body), the graph
Laplacian between two isothermal plates solved directly or by AMG (``network/solver.py``),
k_eff per direction, for the whole bed and its bulk, and profiles (``network/api.py``).

    from particlebed.network import ConditionGrid, NetworkOptions, network_conductivity
    grid = ConditionGrid(pressures_Pa=["20torr", "760torr"])
    r = network_conductivity("pack_330um/packing.csv", grid, NetworkOptions(directions="xyz"))
    [(c.direction, c.k_sg_W_mK, c.k_sg_bulk_W_mK) for c in r.cases]

It imports base, physics, structure and io (to read a packing file), never conduction or dem
(docs/architecture.md); docs/network.md has the model, its checks against the FEM and its
limits.
"""

from particlebed.network.api import (
    NetworkCase,
    NetworkFields,
    NetworkProfile,
    NetworkResult,
    estimate_memory_bytes,
    network_conductivity,
    pair_geometry,
)
from particlebed.network.options import NetworkOptions
from particlebed.physics.conditions import ConditionGrid

__all__ = [
    "ConditionGrid",
    "NetworkCase",
    "NetworkFields",
    "NetworkOptions",
    "NetworkProfile",
    "NetworkResult",
    "estimate_memory_bytes",
    "network_conductivity",
    "pair_geometry",
]
