"""Subgrid contacts against resolved necks on the same cube (issue 13, docs/conduction.md).

    python benchmarks/subgrid_contacts.py sc --diameter 330e-6 \
        --runs "subgrid" "subgrid:cap_radius_R=0.15" "resolved" "resolved:rim_factor=0.025"
    python benchmarks/subgrid_contacts.py sc --diameter 330e-6 --grid paper --runs subgrid resolved
    python benchmarks/subgrid_contacts.py dem --packing runs/p23/packing.csv --edge 2 \
        --runs subgrid resolved

Each run is ``contacts[:key=value;...]``: the contact model and changes to the default
resolution (any MeshResolution field; ``base=quick|fine`` picks another named resolution).
Conditions: ``--grid short`` (27 and 700 C at 20 and 760 Torr) or ``--grid paper`` (27, 100,
220, 300, 420, 500, 700 C x 20, 100, 760 Torr); k_s is the solid-only solve. Prints one
markdown row per run and condition (k in W/m K), the element count and the mesh and solve
times, and with ``--json`` writes everything to a file.
"""

import argparse
import json
import time
from dataclasses import fields, replace

import numpy as np

from particlebed.conduction import ConditionGrid, CubeOptions
from particlebed.conduction.geometry import cube_from_packing, lattice_cube
from particlebed.conduction.mesh import RESOLUTIONS, MeshResolution
from particlebed.conduction.study import cube_conductivity
from particlebed.physics.solid import silica

TORR = 101325.0 / 760.0
GRIDS = {
    "short": [(27.0, 20.0), (27.0, 760.0), (700.0, 20.0), (700.0, 760.0)],
    "paper": [
        (t, p) for t in (27.0, 100.0, 220.0, 300.0, 420.0, 500.0, 700.0) for p in (20, 100, 760)
    ],
}


def resolution_of(spec: str) -> tuple[str, MeshResolution]:
    """``contacts[:key=value;...]`` -> (label, MeshResolution)."""
    contacts, _, rest = spec.partition(":")
    kw = dict(kv.split("=") for kv in rest.split(";") if kv)
    base = RESOLUTIONS[kw.pop("base", "default")]
    types = {f.name: f.type for f in fields(MeshResolution)}
    parsed = {}
    for k, v in kw.items():
        if k not in types:
            raise SystemExit(f"unknown MeshResolution field {k}")
        if v in ("True", "False", "None"):
            parsed[k] = {"True": True, "False": False, "None": None}[v]
        else:
            try:
                parsed[k] = float(v)
            except ValueError:  # a string field (cap_size_region)
                parsed[k] = v
    return spec, replace(base, contacts=contacts, **parsed)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("structure", choices=("sc", "dem"))
    ap.add_argument("--diameter", type=float, default=330e-6)
    ap.add_argument("--packing")
    ap.add_argument("--edge", type=float, default=2.0)
    ap.add_argument("--centre-offset", default="0,0,0", help="cube centre from the middle, D")
    ap.add_argument("--grid", choices=GRIDS, default="short")
    ap.add_argument("--runs", nargs="+", default=["subgrid", "resolved"])
    ap.add_argument("--json")
    args = ap.parse_args()
    mat = silica()
    if args.structure == "sc":
        geom = lattice_cube("sc", args.diameter, mat, 1)
    else:
        from particlebed.io.packing import read_packing
        from particlebed.structure.analysis import free_surface_height

        packing = read_packing(args.packing)
        box = np.array(packing.box_m)
        middle = np.array([box[0] / 2, box[1] / 2, free_surface_height(packing) / 2])
        offset = np.array([float(v) for v in args.centre_offset.split(",")])
        centre = tuple(middle + offset * packing.mean_diameter_m)
        geom = cube_from_packing(packing, mat, args.edge, centre)
    conds = [(t + 273.15, p * TORR) for t, p in GRIDS[args.grid]]
    print(
        f"cube: {geom.structure}, {len(geom.radii_D)} spheres, {len(geom.contacts)} necks, "
        f"edge {geom.edge_D:.3g} D, D = {geom.diameter_m:g} m"
    )
    print(
        "| run | tets | links | mesh (s) | solves (s) | k_s | T (C) | P (Torr) | k_sg | imbalance |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    out = []
    for spec in args.runs:
        label, res = resolution_of(spec)
        t0 = time.perf_counter()
        grid = ConditionGrid(points=conds)
        r, _ = cube_conductivity(geom, mat, grid, CubeOptions(resolution=res))
        wall = time.perf_counter() - t0
        for (tc, p), c in zip(GRIDS[args.grid], r.cases, strict=True):
            print(
                f"| {label} | {r.n_elements} | {r.n_subgrid_links} | {r.timings_s['mesh']:.0f} | "
                f"{r.timings_s['solves']:.0f} | {c.k_s_W_mK:.5f} | {tc:g} | {p:g} | "
                f"{c.k_sg_W_mK:.5f} | {c.flux_imbalance:.1e} |",
                flush=True,
            )
        out.append({"run": label, "wall_s": wall, "result": r.to_dict()})
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
