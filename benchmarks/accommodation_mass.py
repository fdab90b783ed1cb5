"""Sensitivity of k_sg to the solid mass M_s in the Song-Yovanovich accommodation coefficient.

    python benchmarks/accommodation_mass.py [--diameter 330e-6] [--resolution quick]

One simple-cubic cell of silica in N2 (subgrid contacts, Knudsen gas model), meshed once and
solved with M_s = 60.08 g/mol (the SiO2 formula unit: the paper's reading of "molecular weight
of the solid", our default), 20.03 (the mean atomic mass) and 16.00 (oxygen, the atom that
terminates a silica surface). Prints alpha, g and k_sg at 27 / 300 / 700 C and 20 / 760 Torr,
and k_sg relative to the default (docs/conduction.md, "The solid mass in the accommodation
coefficient").
"""

import argparse
from dataclasses import replace

from particlebed.conduction import ConditionGrid
from particlebed.conduction.geometry import lattice_cube
from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
from particlebed.conduction.study import cube_conductivity
from particlebed.physics.gas import gas_interface
from particlebed.physics.solid import silica

TORR = 101325.0 / 760.0
MASSES = (60.08e-3, 20.03e-3, 16.00e-3)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--diameter", type=float, default=330e-6)
    ap.add_argument("--resolution", default="quick")
    args = ap.parse_args()
    base = silica()
    geom = lattice_cube("sc", args.diameter, base, 1)
    mesh = build_mesh(geom, RESOLUTIONS[args.resolution])
    temps = (300.15, 573.15, 973.15)
    press = (20 * TORR, 760 * TORR)
    k = {}
    for m in MASSES:
        material = replace(base, molar_mass_kg_mol=m)
        res, _ = cube_conductivity(geom, material, ConditionGrid(temps, press), mesh=mesh)
        k[m] = {(c.temperature_K, c.pressure_Pa): c.k_sg_W_mK for c in res.cases}
    print(
        "| T0 (C) | P (Torr) | alpha 60.08 / 20.03 / 16.00 | g (nm) 60.08 / 20.03 / 16.00 |", end=""
    )
    print(" k_sg 60.08 (W/m K) | k_sg 20.03 / 60.08 | k_sg 16.00 / 60.08 |")
    print("|---|---|---|---|---|---|---|")
    for T in temps:
        for P in press:
            gis = [gas_interface("N2", T + 0.5, P, m) for m in MASSES]
            alphas = " / ".join(f"{g.accommodation_coefficient:.3f}" for g in gis)
            gs = " / ".join(f"{g.jump_distance_m * 1e9:.0f}" for g in gis)
            k0 = k[MASSES[0]][(T, P)]
            ratios = [k[m][(T, P)] / k0 for m in MASSES[1:]]
            print(
                f"| {T - 273.15:.0f} | {P / TORR:.0f} | {alphas} | {gs} | {k0:.4f} | "
                f"{ratios[0]:.4f} | {ratios[1]:.4f} |"
            )


if __name__ == "__main__":
    main()
