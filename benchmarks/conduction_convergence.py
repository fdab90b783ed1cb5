"""Mesh convergence of the conduction solve (docs/conduction.md).

    python benchmarks/conduction_convergence.py sc --diameter 330e-6
    python benchmarks/conduction_convergence.py dem --packing runs/p330/packing.csv

Prints k_sg at 760 and 20 Torr and k_s for the resolutions quick / default / fine, with
element counts, unknowns per second of the solves and wall times.
"""

import argparse

from particlebed.conduction.geometry import cube_from_packing, lattice_cube
from particlebed.conduction.mesh import RESOLUTIONS
from particlebed.conduction.study import cube_conductivity
from particlebed.physics.solid import silica

TORR = 101325.0 / 760.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("structure", choices=("sc", "dem"))
    ap.add_argument("--diameter", type=float, default=330e-6)
    ap.add_argument("--packing")
    ap.add_argument("--cells", type=int, default=2)
    ap.add_argument("--edge", type=float, default=4.0)
    ap.add_argument("--resolutions", nargs="+", default=["quick", "default", "fine"])
    args = ap.parse_args()
    mat = silica()
    if args.structure == "sc":
        geom = lattice_cube("sc", args.diameter, mat, args.cells)
    else:
        from particlebed.io.packing import read_packing

        geom = cube_from_packing(read_packing(args.packing), mat, args.edge)
    print("| resolution | tets | k_sg 760 Torr | k_sg 20 Torr | k_s | mesh (s) | solves (s) |")
    print("|---|---|---|---|---|---|---|")
    for name in args.resolutions:
        r, _ = cube_conductivity(
            geom, mat, "N2", (300.15,), (760 * TORR, 20 * TORR), RESOLUTIONS[name]
        )
        c760 = [c for c in r.cases if c.pressure_Pa > 1e5][0]
        c20 = [c for c in r.cases if c.pressure_Pa < 1e4][0]
        print(
            f"| {name} | {r.n_elements} | {c760.k_sg_W_mK:.5f} | {c20.k_sg_W_mK:.5f} | "
            f"{c760.k_s_W_mK:.5f} | {r.timings_s['mesh']:.0f} | {r.timings_s['solves']:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
