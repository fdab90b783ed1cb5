"""The cube a benchmark runs on, from its command line: a DEM cube cut from ``--packing`` or
one lattice cell (``--structure``, ``--diameter``); shared by the benchmark scripts."""

import argparse

from particlebed.conduction.geometry import CubeGeometry, cube_from_packing, lattice_cube
from particlebed.physics.solid import SolidMaterial


def add_cube_arguments(ap: argparse.ArgumentParser) -> None:
    """--structure, --diameter, --packing, --edge and --resolution."""
    ap.add_argument("--structure", default="sc")
    ap.add_argument("--diameter", type=float, default=330e-6)
    ap.add_argument("--packing")
    ap.add_argument("--edge", type=float, default=4.0)
    ap.add_argument("--resolution", default="default")


def cube_from_arguments(
    args: argparse.Namespace, material: SolidMaterial
) -> tuple[CubeGeometry, str]:
    """(geometry, label for the printout) of the arguments of :func:`add_cube_arguments`."""
    if args.packing:
        from particlebed.io.packing import read_packing

        geom = cube_from_packing(read_packing(args.packing), material, edge_D=args.edge)
        return geom, f"DEM cube {args.edge:g} D of {args.packing}"
    geom = lattice_cube(args.structure, args.diameter, material, n_cells=1)
    return geom, f"{args.structure} cell, D = {args.diameter * 1e6:.0f} um"
