"""The two gas models side by side on one cube: k_sg over pressure and temperature, the
0.01 Torr gas part against k_s, and what the Knudsen operator costs.

    python benchmarks/gas_model.py --structure sc --diameter 330e-6
    python benchmarks/gas_model.py --packing runs/quick_knudsen/D23um/packing/packing.csv \
        --edge 3 --resolution quick

Prints a markdown table: per condition k_sg of the Knudsen and the jump model, their ratio,
and (per temperature) the 0.01 Torr solve's gas part k_sg(0.01 Torr) - k_s relative to k_s;
then assembly and per-condition times (time.perf_counter; say in BENCHMARKS.md what else ran).
"""

import argparse
import time

import numpy as np

from _cube import add_cube_arguments, cube_from_arguments
from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
from particlebed.conduction.solver import ConductionProblem
from particlebed.conduction.study import gas_pore_size
from particlebed.physics.gas import gas_interface
from particlebed.physics.solid import load_material

TORR = 101325 / 760


def main() -> None:
    ap = argparse.ArgumentParser()
    add_cube_arguments(ap)
    ap.add_argument("--temperatures-C", type=float, nargs="+", default=[27.0, 300.0, 700.0])
    ap.add_argument("--pressures-torr", type=float, nargs="+", default=[20.0, 100.0, 760.0])
    args = ap.parse_args()
    mat = load_material("silica")
    t0 = time.perf_counter()
    geom, label = cube_from_arguments(args, mat)
    mesh = build_mesh(geom, RESOLUTIONS[args.resolution])
    t_mesh = time.perf_counter() - t0
    t0 = time.perf_counter()
    pore = gas_pore_size(geom, mesh)
    t_pore = time.perf_counter() - t0
    t0 = time.perf_counter()
    problem = ConductionProblem(mesh, pore_size_D=pore)
    t_jump_asm = time.perf_counter() - t0
    t0 = time.perf_counter()
    op = problem.knudsen
    t_kn_asm = time.perf_counter() - t0
    print(f"{label}: {mesh.n_elements} tets")
    print(
        f"mesh {t_mesh:.1f} s, pore sizes {t_pore:.2f} s, jump-model assembly {t_jump_asm:.2f} s, "
        f"Knudsen operator {t_kn_asm:.2f} s"
    )
    t0 = time.perf_counter()
    for g in np.logspace(-4, 1, 10):
        op.matrix(1.4, 0.03, g)
    print(f"Knudsen matrix per condition {(time.perf_counter() - t0) / 10 * 1e3:.1f} ms")
    print()
    print("| T (C) | P (Torr) | k_sg knudsen | k_sg jump | knudsen / jump | solve s (kn / jump) |")
    print("|---|---|---|---|---|---|")
    vac_rows = []
    for Tc in args.temperatures_C:
        T = Tc + 273.15 + 0.5
        ks = mat.conductivity(T)
        solid = problem.solve(ks, 0.0, None, key="solid").k_W_mK
        for P in [0.01] + args.pressures_torr:
            gi = gas_interface("N2", T, P * TORR, mat.molar_mass_kg_mol)
            kg, rk = gi.state.conductivity_W_mK, gi.kapitza_resistance_m2K_W
            kn = problem.solve(ks, kg, rk, key=f"kn{P}", jump_distance_m=gi.jump_distance_m)
            jp = problem.solve(ks, kg, rk, key=f"j{P}")
            if P == 0.01:
                vac_rows.append((Tc, solid, kn.k_W_mK - solid, jp.k_W_mK - solid))
                continue
            print(
                f"| {Tc:g} | {P:g} | {kn.k_W_mK:.5f} | {jp.k_W_mK:.5f} | "
                f"{kn.k_W_mK / jp.k_W_mK:.4f} | {kn.solve_time_s:.2f} / {jp.solve_time_s:.2f} |"
            )
    print()
    print("| T (C) | k_s (solid only) | 0.01 Torr gas part, knudsen | jump |")
    print("|---|---|---|---|")
    for Tc, ks, gk, gj in vac_rows:
        print(f"| {Tc:g} | {ks:.5f} | {gk:.2e} ({gk / ks:.1%} of k_s) | {gj:.2e} ({gj / ks:.0%}) |")


if __name__ == "__main__":
    main()
