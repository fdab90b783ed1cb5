"""The network's gas pathways against the exact conductivity of cubic arrays (docs/network.md).

    python benchmarks/network_lattices.py [--ratios 10,100] [--matrix 0.85]

Spheres without contacts on the simple-, body- and face-centred cubic lattices in a continuum
gas (no jump, no neck), k_s / k_g = 10 and 100: the exact k of the infinite array
(``physics.lattice_multipole.cubic_multipole``, Rayleigh's multipole method, no code shared
with the network) against the network of the same lattice. On a Bravais lattice a uniform
temperature gradient solves Kirchhoff's laws exactly, so the network of the infinite array
conducts k_zz = (1 / 2V) sum over one sphere's pairs of H_p d_z^2 (V: volume per sphere); H_p
are the pair conductances of the sphere in the middle of a block of 5 x 5 x 5 cells. Printed:
the exact k / k_g, the network without the gas matrix and with it (C = ``--matrix``, default
the network's), with the deviations, and the share of the face within the near-contact
film's radius r_c (pi r_c^2 / A over the pairs, weighted by H). The network's matrix
coefficient and exponent were fitted to this table (docs/network.md).
"""

import argparse

import numpy as np

from particlebed.network.api import pair_geometry
from particlebed.network.conductances import pair_conductances
from particlebed.packing import Packing
from particlebed.physics.lattice_multipole import CLOSE_PACKED, cubic_multipole
from particlebed.physics.solid import load_material

SITES = {
    "sc": np.array([[0.0, 0.0, 0.0]]),
    "bcc": np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]),
    "fcc": np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]]),
}
FRACTIONS = {
    "sc": (0.3, 0.4, 0.45, 0.5),
    "bcc": (0.3, 0.45, 0.55, 0.6),
    "fcc": (0.3, 0.45, 0.6, 0.65),
}


def lattice_block(lattice: str, fraction: float, diameter_m: float, cells: int = 5) -> Packing:
    """Spheres of ``diameter_m`` on ``lattice`` at the solid ``fraction`` (no contacts)."""
    sites = SITES[lattice]
    edge = (len(sites) * np.pi * diameter_m**3 / (6.0 * fraction)) ** (1.0 / 3.0)
    grid = np.stack(np.meshgrid(*[np.arange(cells)] * 3, indexing="ij"), -1).reshape(-1, 1, 3)
    x = ((grid + sites[None]).reshape(-1, 3) + 0.5) * edge
    return Packing(x, np.full(len(x), diameter_m / 2), (cells * edge,) * 3)


def network_k(
    pk: Packing, ks: float, kg: float, matrix: float | None = None
) -> tuple[float, float]:
    """k_zz / k_g of the infinite array from the pairs of the middle sphere (``matrix``: C of
    the matrix term, default the network's), and the near-contact film's H-weighted share of
    the face (pi r_c^2 / A)."""
    from particlebed.network.conductances import MATRIX_COEFFICIENT

    c = MATRIX_COEFFICIENT if matrix is None else matrix
    geom = pair_geometry(pk, load_material("silica"))
    h = pair_conductances(geom, ks, kg, 0.0, matrix_coefficient=c).total_W_K
    mid = int(np.argmin(np.linalg.norm(pk.positions_m - pk.positions_m.mean(axis=0), axis=1)))
    own = (geom.i == mid) | (geom.j == mid)
    volume = np.prod(pk.box_m) / pk.n_particles
    k = float(np.sum(h[own] * geom.offset_m[own, 2] ** 2) / (2.0 * volume))
    live = own & (geom.face_area_m2 > 0)
    cover = np.pi * geom.cutoff_radius_m[live] ** 2 / geom.face_area_m2[live]
    return k / kg, float(np.average(cover, weights=h[live]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ratios", default="10,100", help="k_s / k_g values")
    ap.add_argument("--matrix", type=float, default=None, help="C (default: the network's)")
    args = ap.parse_args()
    kg, d = 1.0, 330e-6
    print(
        "| lattice | f | k_s/k_g | exact k/k_g | network without matrix | network "
        "| near-contact film's share of the face |"
    )
    print("|---|---|---|---|---|---|---|")
    devs = []
    for lattice, fractions in FRACTIONS.items():
        for f in fractions:
            if f >= CLOSE_PACKED[lattice]:
                continue
            pk = lattice_block(lattice, f, d)
            for ratio in (float(v) for v in args.ratios.split(",")):
                exact = cubic_multipole(lattice, f, ratio * kg, kg, tolerance=1e-6).ratio_to_matrix
                bare, _ = network_k(pk, ratio * kg, kg, 0.0)
                net, cover = network_k(pk, ratio * kg, kg, args.matrix)
                devs.append(100 * (net / exact - 1))
                print(
                    f"| {lattice} | {f:g} | {ratio:g} | {exact:.5f} "
                    f"| {bare:.4f} ({100 * (bare / exact - 1):+.1f} %) "
                    f"| {net:.4f} ({devs[-1]:+.1f} %) | {cover:.2f} |"
                )
    v = np.array(devs)
    print(
        f"\nnetwork against exact: min / mean / max {v.min():+.1f} / {v.mean():+.1f} / "
        f"{v.max():+.1f} %, rms {np.sqrt(np.mean(v**2)):.1f} %"
    )


if __name__ == "__main__":
    main()
