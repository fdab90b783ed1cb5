"""The whole-bed network against the mean of several FEM cubes of the same bed (docs/network.md).

    particlebed conductivity PACKING --cubes 3 -T 27C,220C,500C,700C \
        -P 20torr,100torr,760torr --json --out cubes330 > cubes330.json
    python benchmarks/network_vs_fem_cubes.py PACKING --fem cubes330.json
    python benchmarks/network_vs_fem_cubes.py PACKING --fem cubes_gases.json --gas He

The FEM: ``--cubes N`` non-overlapping 4 D cubes of the bed (default resolution, subgrid
contacts), their mean and sample standard deviation per condition (the cube-to-cube spread of
the bed, not model error). The network: one solve of the whole bed along z (slabs at the
floor and under the free surface) per condition; from it the bulk k (2 D from every side: what
``--model network`` puts in the study's rows) and the k of each FEM cube's own region, the
same estimator over the cube's box (pair dipoles of the spheres by their share of the box,
over the least-squares gradient of the spheres inside). No boundary of the network lies near
a cube, so the comparison has no cube-boundary term. k_s: the solid-only solve in both.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from particlebed.io.packing import read_packing
from particlebed.network.api import _local_k, _regions, _solve_direction, box_shares, pair_geometry
from particlebed.network.conductances import pair_conductances
from particlebed.physics.conditions import ConditionGrid
from particlebed.physics.solid import load_material

sys.path.insert(0, str(Path(__file__).parent))
from network_vs_fem import pathway_shares  # noqa: E402


def cube_weights(pk, centre, edge, share_r):
    """Each sphere's share of the cube (``api.box_shares``: the fraction of a sphere of its
    cell's mean volume inside), and the spheres whose centres lie inside."""
    lo, hi = np.asarray(centre) - edge / 2, np.asarray(centre) + edge / 2
    x = pk.positions_m
    return box_shares(x, share_r, lo, hi), np.all((x >= lo) & (x <= hi), axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("packing")
    ap.add_argument("--fem", required=True, help="JSON of conductivity --cubes N --json")
    ap.add_argument("--gas", default="N2", help="gas (the key of a fem_cubes_gases.py JSON)")
    ap.add_argument("--solid", default="silica")
    args = ap.parse_args()
    fem = json.load(open(args.fem))
    if "statistics" not in fem:  # benchmarks/fem_cubes_gases.py: one entry per gas
        fem = fem[args.gas]
    pk = read_packing(args.packing)
    mat = load_material(args.solid)
    geom = pair_geometry(pk, mat)
    regions = _regions(pk, 0.5, 2.0)
    edge = float(fem["edge_m"])
    cubes = [cube_weights(pk, c, edge, regions["share_radius"]) for c in fem["centres_m"]]
    per_cube = [
        {(round(c["temperature_K"], 2), round(c["pressure_Pa"], 1)): c for c in cube["cases"]}
        for cube in fem["cubes"]
    ]

    def network_ks(h):
        sol = _solve_direction(pk, geom, h, regions, 2, "direct")
        t = sol["plate"].temperature
        local = [_local_k(pk, sol["dipole"], t, w, edge**3, 2, nodes=n) for w, n in cubes]
        return sol["k_bulk"], local, t

    # the pathways of the bulk: each pair's share of the bulk (the mean of its spheres')
    pair_weight = 0.5 * (regions["bulk_weight"][geom.i] + regions["bulk_weight"][geom.j])
    s_bulk, s_local, _ = network_ks(pair_conductances(geom, 1.0, 0.0, 0.0).total_W_K)
    shares = []
    n = len(cubes)
    print(
        f"{args.packing}: {pk.n_particles} spheres, {geom.n_pairs} pairs; {n} FEM cubes of "
        f"{edge / pk.mean_diameter_m:g} D; {args.gas}"
    )
    print()
    print(
        "| T0 (C) | P (Torr) | FEM k_sg, mean +- sd of the cubes | network bulk | dev "
        "| network in the cubes' regions (mean) | dev | dev per cube |"
    )
    print("|---|---|---|---|---|---|---|---|")
    dev_bulk, dev_regions, dev_cubes = [], [], []
    for st in fem["statistics"]:
        T, P = st["temperature_K"], st["pressure_Pa"]
        gi = ConditionGrid([T], [P], args.gas).interface(T + 0.5, P, mat.molar_mass_kg_mol)
        ks = mat.conductivity(T + 0.5)
        pc = pair_conductances(geom, ks, gi.state.conductivity_W_mK, gi.jump_distance_m)
        bulk, local, temp = network_ks(pc.total_W_K)
        shares.append((T, P, st, bulk, pathway_shares(geom, pc, temp, pair_weight)))
        mean_fem = st["k_sg_W_mK"]
        fem_cubes = [pc[(round(T, 2), round(P, 1))]["k_sg_W_mK"] for pc in per_cube]
        per = [100 * (a / b - 1) for a, b in zip(local, fem_cubes, strict=True)]
        dev_bulk.append(100 * (bulk / mean_fem - 1))
        dev_regions.append(100 * (np.mean(local) / mean_fem - 1))
        dev_cubes += per
        print(
            f"| {T - 273.15:.0f} | {P / 133.322:.0f} | {mean_fem:.4f} +- {st['k_sg_std_W_mK']:.4f} "
            f"({100 * st['k_sg_std_W_mK'] / mean_fem:.1f} %) | {bulk:.4f} | {dev_bulk[-1]:+.1f} % "
            f"| {np.mean(local):.4f} | {dev_regions[-1]:+.1f} % | "
            + " / ".join(f"{v:+.1f}" for v in per)
            + " % |"
        )
    st0 = fem["statistics"][0]
    ks0 = mat.conductivity(st0["temperature_K"] + 0.5)
    fem_ks = [pc[next(iter(pc))]["k_s_W_mK"] for pc in per_cube]
    print()
    cubes_ks = " / ".join(f"{v:.5f}" for v in fem_ks)
    print(
        f"k_s at {st0['temperature_K'] - 273.15:.0f} C: FEM cubes {cubes_ks} "
        f"(mean {st0['k_s_W_mK']:.5f} +- {st0['k_s_std_W_mK']:.5f}); network bulk "
        f"{ks0 * s_bulk:.5f} ({100 * (ks0 * s_bulk / st0['k_s_W_mK'] - 1):+.1f} %), in the cubes' "
        f"regions {' / '.join(f'{ks0 * v:.5f}' for v in s_local)} "
        f"({100 * (ks0 * np.mean(s_local) / st0['k_s_W_mK'] - 1):+.1f} % for their mean)"
    )
    print()
    print(
        "Pathways of the bulk's heat along z: the network's neck (with its spreading), "
        "near-contact film, radial tubes and gas matrix; the solid's share k_s / k_sg in both"
    )
    print()
    print(
        "| T0 (C) | P (Torr) | k_s / k_sg FEM | network | neck | near-contact film | tubes "
        "| matrix |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for T, P, st, bulk, sh in shares:
        ks_t = mat.conductivity(T + 0.5)
        fem_share = 100 * st["k_s_W_mK"] / st["k_sg_W_mK"]
        print(
            f"| {T - 273.15:.0f} | {P / 133.322:.0f} | {fem_share:.1f} % "
            f"| {100 * ks_t * s_bulk / bulk:.1f} % | "
            + " | ".join(f"{100 * v:.1f} %" for v in sh)
            + " |"
        )
    rows = (("bulk", dev_bulk), ("cubes' regions, mean", dev_regions), ("per cube", dev_cubes))
    for name, v in rows:
        v = np.array(v)
        print(
            f"k_sg deviation, {name}: min / mean / max {v.min():+.1f} / {v.mean():+.1f} / "
            f"{v.max():+.1f} %, mean |dev| {np.abs(v).mean():.1f} %"
        )


if __name__ == "__main__":
    main()
