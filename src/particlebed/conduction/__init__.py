"""Finite-element conduction through a cube of the bed (paper section II.C).

The public entry point is :func:`conductivity` (a packing, a packing file or a lattice in;
k_sg, k_s, k_g out): ``conductivity(source, ConditionGrid(...), CubeOptions(...))``;
:func:`solve_cube` also returns the cube and the solved problem; with ``CubeOptions(cubes=N)``
(or :func:`solve_cubes`) N non-overlapping cubes of a packing are solved and averaged. The
steps are public too: ``geometry`` (the cube and its necks), ``mesh`` (gmsh), ``solver``
(scikit-fem + pyamg) with its ``linear_solvers``, ``study`` (the conditions of one cube,
:func:`cube_conductivity`) and ``pipeline`` (mesher, mesh store and solver of a cube, each
replaceable: :class:`CubePipeline`).
"""

from particlebed.conduction.api import (
    CubeSolution,
    CubesResult,
    CubeStatistics,
    LatticeSpec,
    conductivity,
    cube_geometry,
    solve_cube,
    solve_cubes,
)
from particlebed.conduction.options import CubeOptions
from particlebed.conduction.pipeline import CubePipeline
from particlebed.conduction.study import ConductivityCase, ConductivityResult, cube_conductivity
from particlebed.physics.conditions import ConditionGrid

__all__ = [
    "ConditionGrid",
    "ConductivityCase",
    "ConductivityResult",
    "CubeOptions",
    "CubePipeline",
    "CubeSolution",
    "CubeStatistics",
    "CubesResult",
    "LatticeSpec",
    "conductivity",
    "cube_conductivity",
    "cube_geometry",
    "solve_cube",
    "solve_cubes",
]
