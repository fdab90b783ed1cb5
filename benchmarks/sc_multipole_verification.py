"""FEM against the exact multipole solution for a simple-cubic array (issue 4, item 5).

    python benchmarks/sc_multipole_verification.py
    python benchmarks/sc_multipole_verification.py --fractions 0.3 0.5 --ratios 10 100

One unit cell of non-touching spheres (faces through the sphere centres, which is the periodic
problem with isothermal top and bottom and adiabatic sides), perfect interfaces, k_matrix = 1.
The reference is ``particlebed.physics.lattice_multipole`` (Rayleigh's method, converged to
1e-6 in the multipole order). The FEM runs on the default resolution scaled by each factor; the
last two are combined by Richardson extrapolation for P1 elements (error ~ h^2).
"""

import argparse
import time

from particlebed.conduction.geometry import lattice_cube
from particlebed.conduction.mesh import RESOLUTIONS
from particlebed.conduction.study import plain_conductivity
from particlebed.physics.lattice_multipole import simple_cubic_multipole
from particlebed.structure.lattice import lattice_gap_for_fraction


def richardson(coarse: float, fine: float, h_ratio: float) -> float:
    """Extrapolate two P1 results (error ~ h^2) with h_fine / h_coarse = h_ratio."""
    r2 = h_ratio**2
    return (fine - r2 * coarse) / (1.0 - r2)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fractions", type=float, nargs="+", default=[0.3, 0.4, 0.45, 0.5])
    ap.add_argument("--ratios", type=float, nargs="+", default=[10.0, 100.0])
    ap.add_argument("--scales", type=float, nargs="+", default=[0.5, 0.35, 0.25])
    args = ap.parse_args()
    print(
        "| f | k_s/k_m | multipole k/k_m (order) | FEM finest (tets) | error | "
        "Richardson | error | FEM wall (s) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for f in args.fractions:
        geom = lattice_cube("sc", 1.0, None, 1, gap_D=lattice_gap_for_fraction("sc", f))
        for ratio in args.ratios:
            exact = simple_cubic_multipole(f, ratio, 1.0)
            values, tets = [], 0
            t0 = time.perf_counter()
            for s in args.scales:
                r, _ = plain_conductivity(geom, ratio, 1.0, None, RESOLUTIONS["default"].scaled(s))
                values.append(r.cases[0].k_sg_W_mK)
                tets = r.n_elements
            wall = time.perf_counter() - t0
            ext = richardson(values[-2], values[-1], args.scales[-1] / args.scales[-2])
            k = exact.ratio_to_matrix
            print(
                f"| {f:g} | {ratio:g} | {k:.5f} ({exact.order}) | {values[-1]:.5f} ({tets}) | "
                f"{values[-1] / k - 1:+.2%} | {ext:.5f} | {ext / k - 1:+.2%} | {wall:.0f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
