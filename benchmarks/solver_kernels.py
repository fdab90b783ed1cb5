"""The solver's compiled kernels against scipy's and pyamg's, and a cube's solve sequence, on
one and two numba threads.

    python benchmarks/solver_kernels.py --packing runs/p330/packing.csv --edge 4
    python benchmarks/solver_kernels.py --structure sc --diameter 330e-6   # a small check

Meshes the cube (as ``particlebed conductivity`` does), builds its Knudsen matrix at 27 C,
760 Torr, and prints, per thread count, milliseconds per call and the ratio to the library:
the sparse product (``multigrid.csr_matvec`` against scipy's ``A @ x``), one Gauss-Seidel
sweep of the finest level (``multigrid.block_gauss_seidel`` in the solver's two z slabs
against pyamg's ``gauss_seidel``) and one V-cycle (``multigrid.VCycle`` against pyamg's
``aspreconditioner``); then the solid-only solve and four conditions (27 / 700 C x 20 / 760
Torr) with their CG iterations, and whether k is the same to the last bit on both thread
counts. Time it with nothing else running (BENCHMARKS.md says what did).
"""

import argparse
import time

import numba
import numpy as np
import pyamg

from _cube import add_cube_arguments, cube_from_arguments
from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
from particlebed.conduction.multigrid import (
    CompiledCSR,
    VCycle,
    block_gauss_seidel,
    block_plan,
    csr_matvec,
    slab_order,
)
from particlebed.conduction.solver import SMOOTHER_BLOCKS, ConductionProblem
from particlebed.conduction.study import gas_pore_size
from particlebed.physics.gas import gas_interface
from particlebed.physics.solid import load_material

TORR = 101325 / 760


def _ms(f, repeat: int) -> float:
    f()
    t0 = time.perf_counter()
    for _ in range(repeat):
        f()
    return 1e3 * (time.perf_counter() - t0) / repeat


def main() -> None:
    ap = argparse.ArgumentParser()
    add_cube_arguments(ap)
    ap.add_argument("--repeat", type=int, default=10)
    args = ap.parse_args()
    mat = load_material("silica")
    geom, label = cube_from_arguments(args, mat)
    mesh = build_mesh(geom, RESOLUTIONS[args.resolution])
    problem = ConductionProblem(mesh, pore_size_D=gas_pore_size(geom, mesh))
    tm = 300.15 + 0.5
    gi = gas_interface("N2", tm, 760 * TORR, mat.molar_mass_kg_mol)
    A = problem.knudsen.matrix(mat.conductivity(tm), gi.state.conductivity_W_mK, 0.01).tocsr()
    order, blocks = slab_order(mesh.points[2], SMOOTHER_BLOCKS)
    A_slabs = A[order][:, order].tocsr()
    C, C_slabs = CompiledCSR(A), CompiledCSR(A_slabs)
    plan = block_plan(C_slabs, blocks)
    ml = pyamg.ruge_stuben_solver(
        A_slabs,
        strength=("classical", {"theta": 0.5}),
        presmoother=("gauss_seidel", {"sweep": "forward"}),
        postsmoother=("gauss_seidel", {"sweep": "backward"}),
        max_coarse=500,
    )
    ours, theirs = VCycle(ml, blocks), ml.aspreconditioner(cycle="V")
    x = np.random.default_rng(0).random(A.shape[0])
    y = x.copy()
    print(f"{label}: {mesh.n_elements} tets, {A.shape[0]} unknowns, {A.nnz} nonzeros")
    print("\n| kernel | threads | ours (ms) | library (ms) | ratio |\n|---|---|---|---|---|")
    lib = {
        "product": _ms(lambda: A @ x, args.repeat),
        "Gauss-Seidel sweep": _ms(
            lambda: pyamg.relaxation.relaxation.gauss_seidel(A_slabs, y, x), args.repeat
        ),
        "V-cycle": _ms(lambda: theirs @ x, max(1, args.repeat // 3)),
    }
    available = numba.config.NUMBA_NUM_THREADS
    k_by_threads = {}
    for threads in sorted({1, min(2, available)}):
        numba.set_num_threads(threads)
        mine = {
            "product": _ms(lambda: csr_matvec(C, x), args.repeat),
            "Gauss-Seidel sweep": _ms(
                lambda: block_gauss_seidel(C_slabs, y, x, True, blocks, plan), args.repeat
            ),
            "V-cycle": _ms(lambda: ours @ x, max(1, args.repeat // 3)),
        }
        for name, t in mine.items():
            print(f"| {name} | {threads} | {t:.1f} | {lib[name]:.1f} | {lib[name] / t:.2f} |")
        sequence = ConductionProblem(mesh, pore_size_D=problem.pore_size_D)
        t0 = time.perf_counter()
        rows = [("solid only", sequence.solve(1.0, 0.0, None, key="vacuum"))]
        sequence.forget("vacuum")
        for T, P in ((27, 20), (27, 760), (700, 20), (700, 760)):
            tm = T + 273.15 + 0.5
            g = gas_interface("N2", tm, P * TORR, mat.molar_mass_kg_mol)
            s = sequence.solve(
                mat.conductivity(tm),
                g.state.conductivity_W_mK,
                g.kapitza_resistance_m2K_W,
                key="gas",
                jump_distance_m=g.jump_distance_m,
            )
            rows.append((f"{T} C, {P} Torr", s))
        total = time.perf_counter() - t0
        print(f"\nsolve sequence on {threads} thread(s) (Knudsen set-up included): {total:.1f} s")
        for name, s in rows:
            print(
                f"  {name}: k {s.k_W_mK:.6g} W/m K, {s.iterations} iterations, "
                f"{s.solve_time_s:.1f} s"
            )
        k_by_threads[threads] = [s.k_W_mK for _, s in rows]
        print()
    ks = list(k_by_threads.values())
    print("k the same to the last bit on every thread count:", all(k == ks[0] for k in ks))


if __name__ == "__main__":
    main()
