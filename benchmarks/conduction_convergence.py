"""Mesh convergence of the conduction solve (docs/conduction.md).

    python benchmarks/conduction_convergence.py sc --diameter 330e-6
    python benchmarks/conduction_convergence.py dem --packing runs/p330/packing.csv
    python benchmarks/conduction_convergence.py dem --packing runs/p330/packing.csv \
        --resolutions quick --edge 3 --shifts 0,0,0 1,0,0 0,1,0   # cube position (S2)

Prints k_sg at 760 and 20 Torr and k_s for the resolutions quick / default / fine, with
element counts, unknowns per second of the solves and wall times.
"""

import argparse

import numpy as np

from particlebed.conduction import ConditionGrid, CubeOptions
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
    ap.add_argument(
        "--shifts", nargs="+", default=["0,0,0"], help="cube centre offsets from the middle, D"
    )
    args = ap.parse_args()
    mat = silica()
    if args.structure == "sc":
        geom = lattice_cube("sc", args.diameter, mat, args.cells)
    else:
        from particlebed.io.packing import read_packing

        packing = read_packing(args.packing)
    geoms = []
    for shift in args.shifts:
        if args.structure == "sc":
            geoms.append((shift, geom))
            continue
        offset = np.array([float(v) for v in shift.split(",")]) * packing.mean_diameter_m
        middle = _middle(packing)
        geoms.append((shift, cube_from_packing(packing, mat, args.edge, tuple(middle + offset))))
    print(
        "| shift (D) | resolution | tets | solid fraction | k_sg 760 Torr | k_sg 20 Torr | k_s | "
        "mesh (s) | solves (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for shift, g in geoms:
        for name in args.resolutions:
            grid = ConditionGrid((300.15,), (760 * TORR, 20 * TORR))
            r, _ = cube_conductivity(g, mat, grid, CubeOptions(resolution=RESOLUTIONS[name]))
            c760 = [c for c in r.cases if c.pressure_Pa > 1e5][0]
            c20 = [c for c in r.cases if c.pressure_Pa < 1e4][0]
            print(
                f"| {shift} | {name} | {r.n_elements} | {r.solid_fraction:.4f} | "
                f"{c760.k_sg_W_mK:.5f} | {c20.k_sg_W_mK:.5f} | {c760.k_s_W_mK:.5f} | "
                f"{r.timings_s['mesh']:.0f} | {r.timings_s['solves']:.0f} |",
                flush=True,
            )


def _middle(packing) -> np.ndarray:
    """The default cube centre of ``cube_from_packing``, m: lateral centre, half the bed height."""
    from particlebed.structure.analysis import free_surface_height

    box = np.asarray(packing.box_m)
    return np.array([box[0] / 2, box[1] / 2, free_surface_height(packing) / 2])


if __name__ == "__main__":
    main()
