"""Solve cost over the paper's (T, P) grid on one mesh, for several solver settings.

    python benchmarks/conduction_grid.py [--diameter 330e-6] [--cells 2] [--resolution quick]
        [--packing PACKING.csv --edge 4] [--mesh-cache FILE.npz]
        [--snapshots 0,6] [--reuse-within 0,2] [--preconditioner classical,smoothed_aggregation]
        [--rtol 1e-8,1e-10] [--blas-threads 1,0]

Meshes one cube (a simple-cubic cell by default, or a cube of a packing), then runs the 21
conditions (T0 in 27..700 C, 20 / 100 / 760 Torr) plus the solid-only solve once per
combination of the listed settings (``--blas-threads 0``: BLAS left as it is). Prints CG
iterations, time per iteration and the assembly + solve time per combination, and the
largest relative difference of k_sg from the first combination (all solve the same systems, so
it must stay at the level of the CG tolerances). ``--snapshots 6 --reuse-within 2`` are the
solver's settings before every solve started from the same state (faster, but a condition's k
then depends on the conditions solved before it).
"""

import argparse
import itertools
import time

import numpy as np

from particlebed.conduction import ConditionGrid, CubeOptions
from particlebed.conduction.geometry import cube_from_packing, lattice_cube
from particlebed.conduction.linear_solvers import AmgConjugateGradients
from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
from particlebed.conduction.mesh_store import load_mesh, save_mesh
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
    ap.add_argument("--mesh-cache", default=None, help="reuse / keep the mesh in this .npz")
    ap.add_argument("--snapshots", default="0")
    ap.add_argument("--reuse-within", default="0", help="log10 window of AMG reuse (0: none)")
    ap.add_argument("--preconditioner", default="classical")
    ap.add_argument("--rtol", default="1e-8")
    ap.add_argument("--blas-threads", default="1")
    args = ap.parse_args()
    mat = silica()
    if args.packing:
        from particlebed.io.packing import read_csv

        geom = cube_from_packing(read_csv(args.packing), mat, args.edge)
    else:
        geom = lattice_cube("sc", args.diameter, mat, args.cells)
    key = repr((args.packing, args.diameter, args.cells, args.edge, args.resolution))
    mesh = load_mesh(args.mesh_cache, key) if args.mesh_cache else None
    if mesh is None:
        t0 = time.perf_counter()
        mesh = build_mesh(geom, RESOLUTIONS[args.resolution])
        print(f"mesh: {time.perf_counter() - t0:.1f} s")
        if args.mesh_cache:
            save_mesh(mesh, args.mesh_cache, key)
    print(f"mesh: {mesh.n_elements} tets")
    temps = tuple(t + 273.15 for t in PAPER_T_C)
    press = tuple(p * TORR for p in PAPER_P_TORR)
    ref = None
    combos = itertools.product(
        args.preconditioner.split(","),
        [float(r) for r in args.rtol.split(",")],
        [int(s) for s in args.snapshots.split(",")],
        [float(w) for w in args.reuse_within.split(",")],
        [int(b) for b in args.blas_threads.split(",")],
    )
    for prec, rtol, snaps, reuse, blas in combos:
        ConductionProblem.max_snapshots = snaps
        ConductionProblem.default_solver = AmgConjugateGradients(
            preconditioner=prec, reuse_within=reuse, blas_threads=blas or None
        )
        t0 = time.perf_counter()
        grid = ConditionGrid(temps, press)
        res, _ = cube_conductivity(geom, mat, grid, CubeOptions(rtol=rtol), mesh=mesh)
        wall = time.perf_counter() - t0
        k = np.array([c.k_sg_W_mK for c in res.cases])
        its = [c.iterations for c in res.cases]
        diff = "" if ref is None else f", max |dk/k| vs first {np.max(np.abs(k / ref - 1)):.1e}"
        ref = k if ref is None else ref
        print(
            f"{prec}, rtol {rtol:.0e}, snapshots {snaps}, reuse within {reuse:g}, "
            f"BLAS threads {blas or 'as set'}: "
            f"{len(k)} conditions, {wall:.1f} s (assembly + solves), CG iterations {sum(its)} "
            f"(per condition {min(its)}..{max(its)}), "
            f"{1e3 * res.timings_s['solves'] / max(sum(its), 1):.0f} ms per iteration{diff}",
            flush=True,
        )


if __name__ == "__main__":
    main()
