"""Solve cost over the paper's (T, P) grid on one mesh, with and without the Galerkin initial
guess from earlier solutions (ConductionProblem.max_snapshots).

    python benchmarks/conduction_grid.py [--diameter 330e-6] [--cells 2] [--resolution quick]
        [--packing PACKING.csv --edge 4] [--snapshots 0,1,6]

Meshes one cube (simple-cubic cell by default, or a cube of a packing), then runs the 21
conditions (T0 in 27..700 C, 20 / 100 / 760 Torr) plus the solid-only solve once per snapshot
setting. Prints CG iterations and solve time per setting and the largest relative difference
of k_sg between settings (they solve the same systems to the same tolerance, so it must stay
at the solver tolerance).
"""

import argparse
import time

import numpy as np

from particlebed.conduction.geometry import cube_from_packing, lattice_cube
from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
from particlebed.conduction.solver import ConductionProblem
from particlebed.conduction.study import cube_conductivity
from particlebed.physics.solid import silica
from particlebed.reproduce import PAPER_P_TORR, PAPER_T_C, TORR


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--diameter", type=float, default=330e-6)
    ap.add_argument("--cells", type=int, default=2)
    ap.add_argument("--resolution", default="quick")
    ap.add_argument("--packing", default=None)
    ap.add_argument("--edge", type=float, default=4.0)
    ap.add_argument("--snapshots", default="0,1,6")
    args = ap.parse_args()
    mat = silica()
    if args.packing:
        from particlebed.io.packing import read_csv

        geom = cube_from_packing(read_csv(args.packing), mat, args.edge)
    else:
        geom = lattice_cube("sc", args.diameter, mat, args.cells)
    t0 = time.perf_counter()
    mesh = build_mesh(geom, RESOLUTIONS[args.resolution])
    print(f"mesh: {mesh.n_elements} tets, {time.perf_counter() - t0:.1f} s")
    temps = tuple(t + 273.15 for t in PAPER_T_C)
    press = tuple(p * TORR for p in PAPER_P_TORR)
    ref = None
    for m in (int(s) for s in args.snapshots.split(",")):
        ConductionProblem.max_snapshots = m
        t0 = time.perf_counter()
        res, _ = cube_conductivity(geom, mat, "N2", temps, press, mesh=mesh)
        wall = time.perf_counter() - t0
        k = np.array([c.k_sg_W_mK for c in res.cases])
        its = [c.iterations for c in res.cases]
        diff = "" if ref is None else f", max |dk/k| vs first {np.max(np.abs(k / ref - 1)):.1e}"
        ref = k if ref is None else ref
        print(
            f"snapshots {m}: {len(k)} conditions, {wall:.1f} s (assembly + solves), "
            f"CG iterations total {sum(its)} (per condition {min(its)}..{max(its)}){diff}"
        )


if __name__ == "__main__":
    main()
