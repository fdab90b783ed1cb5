"""The thermal network against the FEM on the same spheres (docs/network.md).

    particlebed conductivity --structure sc -D 330e-6 --cube 1 --resolution default \
        -T 27C,300C,700C -P 20torr,100torr,760torr --json > sc330_default.json
    python benchmarks/network_vs_fem.py sc --fem sc330_default.json

    particlebed conductivity PACKING --cube 3 --resolution quick -T 27C,700C \
        -P 20torr,100torr,760torr --json > cube.json
    python benchmarks/network_vs_fem.py cube PACKING --fem cube.json --edge 3

``sc``: the simple-cubic lattice. Its faces are mirror planes, so the FEM cell is the infinite
lattice, whose network conducts k = H / d (only the six face neighbours carry heat): H of an
interior pair of a 4-cell block, and the whole-bed solve of a 6-cell block beside it. Also the
cut-off radius r_c = f R instead of the face (sensitivity).

``cube``: the FEM cube of a packing (``conduction.cube_from_packing``: the same spheres, moved
to the exact JKR necks). ``--fem`` is the JSON of ``particlebed conductivity --json``, or a bed
folder of ``particlebed reproduce`` / ``run`` (``runs/full/D330um``): then the packing is the
folder's ``packing_*/packing.csv``, the FEM numbers are its stored cases of the central cube
(``cases/dem_<D>um_s<seed>_<T>K_<P>Pa.json``; the cube is cut again with the cases' edge at the
default centre, as the study cuts it, and must hold the cases' spheres and necks) and the gas and
gas model are the cases' own:

    python benchmarks/network_vs_fem.py cube --fem runs/full/D330um

The network takes the spheres whose centres lie inside the cube's
cross-section E x E and that reach into it; the spheres cut by the bottom face are held at T0,
those cut by the top face at T0 + 1 K (a cut sphere is nearly isothermal: k_s / k_g ~ 50),
k = Q E / E^2. The FEM keeps the parts of the spheres outside the cross-section that reach in,
and the cut spheres conduct inside themselves, so the two differ at the cube's faces by an
amount that is not small for a 3 D cube (docs/network.md). The bulk k of the whole bed is
printed beside it.
"""

import argparse
import json
import re
from pathlib import Path

import numpy as np

from particlebed.network import ConditionGrid, NetworkOptions


def _cases(path):
    return {
        (round(c["temperature_K"], 2), round(c["pressure_Pa"], 1)): c
        for c in json.load(open(path))["cases"]
    }


def sc(args) -> None:
    from particlebed.network.api import pair_geometry
    from particlebed.network.conductances import pair_conductances
    from particlebed.physics.gas import gas_interface
    from particlebed.physics.solid import load_material
    from particlebed.structure.lattice import lattice_packing

    mat = load_material("silica")
    fem = _cases(args.fem)
    pk = lattice_packing("sc", args.diameter, (4, 4, 4))
    print(
        "| cut-off | T0 (C) | P (Torr) | FEM k_sg | network k_sg | dev | FEM k_s | network k_s | "
        "FEM k_g | network k_g | dev k_g | matrix share |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for cut in ["face"] + [float(f) for f in args.fractions]:
        geom = pair_geometry(pk, mat, cutoff=cut)
        mid = pk.positions_m[geom.i] + 0.5 * geom.offset_m
        p = int(
            np.argmin(
                np.linalg.norm(mid - pk.positions_m.mean(axis=0), axis=1) + 1e3 * ~geom.contact
            )
        )
        d = geom.distance_m[p]
        for (T, P), c in sorted(fem.items()):
            tm = T + 0.5
            ks = mat.conductivity(tm)
            gi = gas_interface("N2", tm, P, mat.molar_mass_kg_mol)
            pc = pair_conductances(geom, ks, gi.state.conductivity_W_mK, gi.jump_distance_m)
            k = pc.total_W_K[p] / d
            k_s = pair_conductances(geom, ks, 0.0, 0.0).total_W_K[p] / d
            fk, fs, fg = c["k_sg_W_mK"], c["k_s_W_mK"], c["k_g_W_mK"]
            cells = [str(cut), f"{T - 273.15:.0f}", f"{P / 133.322:.0f}", f"{fk:.4f}", f"{k:.4f}"]
            cells += [f"{100 * (k / fk - 1):+.1f} %", f"{fs:.5f}", f"{k_s:.5f}", f"{fg:.4f}"]
            cells += [f"{k - k_s:.4f}", f"{100 * ((k - k_s) / fg - 1):+.1f} %"]
            cells += [f"{pc.matrix_W_K[p] / d / k:.2f}"]
            print("| " + " | ".join(cells) + " |")
    a = geom.neck_radius_m[p]
    a_r = a / (args.diameter / 2)
    print(f"a / R = {a_r:.5f}; k_s a / R at 27 C = {mat.conductivity(300.65) * a_r:.5f}")
    from particlebed.network import network_conductivity

    temps = sorted({T for T, _ in fem})
    press = sorted({P for _, P in fem})
    r = network_conductivity(
        lattice_packing("sc", args.diameter, (6, 6, 6)), ConditionGrid(temps, press), None, mat
    )
    print("6-cell block, whole bed (plates) / bulk, W/m K:")
    for c in r.cases:
        t, p_torr = c.temperature_K - 273.15, c.pressure_Pa / 133.322
        print(f"  {t:.0f} C {p_torr:.0f} Torr: {c.k_sg_W_mK:.4f} / {c.k_sg_bulk_W_mK:.4f}")


#: A stored case of a bed folder's central DEM cube (cube 0: no ``_c<k>`` in the name).
_CUBE0_CASE = re.compile(r"dem_[0-9.]+um_s\d+_[0-9.]+K_[0-9.e+]+Pa\.json")


def _bed_folder(folder: Path) -> tuple[Path, dict, dict]:
    """(packing file, FEM cases by (T, P), their common inputs) of a study's bed folder."""
    cases, inputs = {}, {}
    for path in sorted(folder.glob("cases/dem_*.json")):
        if not _CUBE0_CASE.fullmatch(path.name):
            continue
        c = json.loads(path.read_text())
        inp = c["inputs"]
        common = {k: inp[k] for k in ("cube", "study", "gas")}
        if inputs and common != inputs:
            raise SystemExit(f"{path}: stored with other inputs than the folder's other cases")
        inputs = common
        cases[(round(inp["temperature_K"], 2), round(inp["pressure_Pa"], 1))] = c
    if not cases:
        raise SystemExit(f"{folder}: no finished cases of the DEM cube (cases/dem_*.json)")
    seeds = {re.search(r"um_s(\d+)_", p.name).group(1) for p in folder.glob("cases/dem_*.json")}
    packs = [p for s in seeds for p in folder.glob(f"packing_*_s{s}/packing.csv")]
    if len(packs) != 1:
        raise SystemExit(f"{folder}: expected one packing_*/packing.csv, found {len(packs)}")
    return packs[0], cases, inputs


def _pathway_shares(geom, pc, temperature) -> tuple[float, float, float]:
    """Shares of the network's heat flux (the pairs' dipoles along z, which make up the mean
    flux) through the neck (with its spreading), the gas films (near-contact and radial tubes)
    and the gas matrix: each pair's heat splits in the ratio of its parallel branches."""
    neck, near, tubes, matrix = pathway_shares(geom, pc, temperature)
    return neck, near + tubes, matrix


def pathway_shares(geom, pc, temperature, weight=None) -> tuple[float, float, float, float]:
    """Shares of the network's heat flux along z (the pairs' dipoles, times ``weight`` per
    pair if given) through the neck (with its spreading), the near-contact film, the radial
    tubes and the gas matrix, the parallel branches of 1 / (1 / (half + matrix) + body)."""
    q = pc.total_W_K * np.nan_to_num(temperature[geom.i] - temperature[geom.j])
    dip = q * geom.offset_m[:, 2] * (1.0 if weight is None else weight)
    surface = pc.half_space_W_K + pc.matrix_W_K
    with np.errstate(divide="ignore", invalid="ignore"):
        share = [np.where(surface > 0, v / surface, 0.0) for v in (
            pc.half_space_W_K - pc.gas_W_K, pc.gas_W_K - pc.tubes_W_K, pc.tubes_W_K,
            pc.matrix_W_K)]  # fmt: skip
    total = dip.sum()
    return tuple(float((dip * f).sum() / total) for f in share)


def cube(args) -> None:
    from particlebed.conduction.geometry import cube_from_packing
    from particlebed.io.packing import read_packing
    from particlebed.network import network_conductivity
    from particlebed.network.api import pair_geometry
    from particlebed.network.conductances import pair_conductances
    from particlebed.network.solver import solve_plates
    from particlebed.physics.gas import gas_interface
    from particlebed.physics.solid import load_material
    from particlebed.structure.packing import Packing
    from particlebed.study import CUBE_WALL_MARGIN_D

    gas, gas_model, edge = args.gas, "knudsen", args.edge
    if Path(args.fem).is_dir():  # a study's bed folder: its packing, cases, gas and cube edge
        packing, fem, inputs = _bed_folder(Path(args.fem))
        gas, gas_model = inputs["study"]["gas"], inputs["study"]["gas_model"]
        edge = inputs["cube"]["edge_D"] if args.edge is None else args.edge
        print(
            f"{args.fem}: {len(fem)} FEM cases of the {edge:g} D cube "
            f"({inputs['cube']['spheres']} spheres, {inputs['cube']['necks']} necks, "
            f"{inputs['cube']['res']} resolution, {inputs['study']['contacts']} contacts), "
            f"{gas}, {gas_model}; packing {packing}"
        )
    else:
        if args.packing is None:
            raise SystemExit("cube: a PACKING with --fem JSON (or --fem a bed folder)")
        packing, fem, inputs = args.packing, _cases(args.fem), None
        edge = 3.0 if edge is None else edge
    mat = load_material(inputs["study"]["solid"] if inputs else "silica")
    bed = read_packing(packing)
    cg = cube_from_packing(bed, mat, edge, wall_margin_D=CUBE_WALL_MARGIN_D)
    if inputs and (len(cg.radii_D), len(cg.contacts)) != (
        inputs["cube"]["spheres"],
        inputs["cube"]["necks"],
    ):
        raise SystemExit(
            f"the cube cut here ({len(cg.radii_D)} spheres, {len(cg.contacts)} necks) is not the "
            "FEM's"
        )
    dm = cg.diameter_m
    x = cg.surrounding_centres_D * dm
    r = cg.surrounding_radii_D * dm
    e = cg.edge_D * dm
    # spheres whose centres lie inside the cube's cross-section and that reach into it
    reach = np.all((x[:, :2] > 0) & (x[:, :2] < e), axis=1) & (x[:, 2] + r > 0) & (x[:, 2] - r < e)
    x, r = x[reach], r[reach]
    pk = Packing(x, r, (e, e, e))
    geom = pair_geometry(pk, mat)
    low = np.flatnonzero(x[:, 2] - r < 0)
    high = np.flatnonzero(x[:, 2] + r > e)
    grid = ConditionGrid(sorted({T for T, _ in fem}), sorted({P for _, P in fem}), gas)
    options = NetworkOptions(gas_model=gas_model, keep_fields=False)
    whole = network_conductivity(bed, grid, options, mat)
    bulk = {(round(c.temperature_K, 2), round(c.pressure_Pa, 1)): c for c in whole.cases}
    print(
        f"cube {edge:g} D: {len(r)} spheres reach into it, {int(geom.contact.sum())} contacts; "
        f"{len(low)} / {len(high)} held at the bottom / top; the whole bed: "
        f"{whole.n_spheres} spheres, {whole.n_bulk_spheres} in its bulk"
    )

    def dev(a, b):
        return f"{100 * (a / b - 1):+.1f} %"

    print(
        "\n| T0 (C) | P (Torr) | FEM k_sg | network cube | dev | FEM k_s | network k_s | dev "
        "| FEM k_g | network k_g | dev | network bulk of the bed | dev | bulk k_s | dev |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    shares, devs = [], {"k_sg": [], "k_s": [], "k_g": [], "bulk": [], "bulk k_s": []}
    for (T, P), c in sorted(fem.items()):
        tm = T + 0.5
        ks = mat.conductivity(tm)
        gi = gas_interface(gas, tm, P, mat.molar_mass_kg_mol)
        pc = pair_conductances(
            geom, ks, gi.state.conductivity_W_mK, gi.jump_distance_m, gas_model=gas_model
        )
        sol = solve_plates(len(r), geom.i, geom.j, pc.total_W_K, low, high)
        hs = pair_conductances(geom, ks, 0.0, 0.0).total_W_K
        qs = solve_plates(len(r), geom.i, geom.j, hs, low, high).heat_in_W_K
        k, k_s = sol.heat_in_W_K / e, qs / e
        k_g = k - k_s
        fk, fs, fg = c["k_sg_W_mK"], c["k_s_W_mK"], c["k_g_W_mK"]
        b = bulk[(T, P)]
        for name, a, ref in (("k_sg", k, fk), ("k_s", k_s, fs), ("k_g", k_g, fg)):
            devs[name].append(a / ref - 1)
        devs["bulk"].append(b.k_sg_bulk_W_mK / fk - 1)
        devs["bulk k_s"].append(b.k_s_bulk_W_mK / fs - 1)
        print(
            f"| {T - 273.15:.0f} | {P / 133.322:.0f} | {fk:.4f} | {k:.4f} | {dev(k, fk)} | "
            f"{fs:.5f} | {k_s:.5f} | {dev(k_s, fs)} | {fg:.4f} | {k_g:.4f} | {dev(k_g, fg)} | "
            f"{b.k_sg_bulk_W_mK:.4f} | {dev(b.k_sg_bulk_W_mK, fk)} | {b.k_s_bulk_W_mK:.5f} | "
            f"{dev(b.k_s_bulk_W_mK, fs)} |"
        )
        neck, film, matrix = _pathway_shares(geom, pc, sol.temperature)
        shares.append((T, P, fs / fk, k_s / k, neck, film, matrix))
    print(
        "\ndeviation from the FEM, min / mean / max: "
        + "; ".join(
            f"{name} {100 * min(v):+.1f} / {100 * np.mean(v):+.1f} / {100 * max(v):+.1f} %"
            for name, v in devs.items()
        )
    )
    print(
        "\nPathways (shares of k_sg): FEM and network k_s (solid-only solve) / k_sg; the "
        "network's heat through the necks (with their spreading), the gas films (near-contact "
        "and outer) and the gas matrix"
    )
    print("\n| T0 (C) | P (Torr) | FEM k_s | network k_s | network: neck | films | matrix |")
    print("|---|---|---|---|---|---|---|")
    for T, P, fs, ns, neck, film, matrix in shares:
        print(
            f"| {T - 273.15:.0f} | {P / 133.322:.0f} | {100 * fs:.1f} % | {100 * ns:.1f} % | "
            f"{100 * neck:.1f} % | {100 * film:.1f} % | {100 * matrix:.1f} % |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    a = sub.add_parser("sc")
    a.add_argument("--fem", required=True, help="JSON of particlebed conductivity --json")
    a.add_argument("--diameter", type=float, default=330e-6)
    a.add_argument("--fractions", nargs="*", default=["0.85", "0.7", "0.5"])
    b = sub.add_parser("cube")
    b.add_argument("packing", nargs="?", help="the packing (not with --fem FOLDER)")
    b.add_argument(
        "--fem",
        required=True,
        help="JSON of particlebed conductivity --json, or a reproduce / run bed folder",
    )
    b.add_argument(
        "--edge", type=float, help="cube edge, D (default 3, or the bed folder's cases' edge)"
    )
    b.add_argument("--gas", default="N2", help="the gas of a --fem JSON (default N2)")
    args = ap.parse_args()
    (sc if args.what == "sc" else cube)(args)


if __name__ == "__main__":
    main()
