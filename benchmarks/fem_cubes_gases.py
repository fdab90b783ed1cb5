"""FEM cubes of one bed in several gases, each cube meshed once (docs/network.md, He / Ar).

    python benchmarks/fem_cubes_gases.py PACKING --cubes 3 --gases He,Ar \
        -T 27C,500C -P 20torr,760torr --out cubes_gases.json

The cubes are ``conduction.geometry.cube_centres``' first N (the ones ``particlebed
conductivity --cubes N`` takes); each is cut and meshed once and solved for every gas
(``conduction.api.solve_cube`` with the first gas's mesh for the others). Writes, per gas, the
JSON that ``particlebed conductivity --cubes N --json`` writes (centres, each cube's cases and
the mean and sample standard deviation per condition), read by
``benchmarks/network_vs_fem_cubes.py --fem``.
"""

import argparse
import dataclasses
import json

import numpy as np

from particlebed.conduction.api import solve_cube
from particlebed.conduction.geometry import cube_centres, cube_from_packing
from particlebed.conduction.options import CubeOptions
from particlebed.io.packing import read_packing
from particlebed.physics.conditions import ConditionGrid
from particlebed.physics.solid import load_material
from particlebed.units import parse_pressure, parse_temperature


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("packing")
    ap.add_argument("--cubes", type=int, default=3)
    ap.add_argument("--gases", default="He,Ar")
    ap.add_argument("-T", default="27C,500C")
    ap.add_argument("-P", default="20torr,760torr")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    pk = read_packing(args.packing)
    mat = load_material("silica")
    temps = [parse_temperature(v) for v in args.T.split(",")]
    press = [parse_pressure(v) for v in args.P.split(",")]
    gases = args.gases.split(",")
    centres = cube_centres(pk, 4.0, args.cubes)
    out = {g: {"n_cubes": args.cubes, "edge_m": 4.0 * pk.mean_diameter_m,
               "centres_m": centres.tolist(), "cubes": []} for g in gases}  # fmt: skip
    for c in centres:
        geom = cube_from_packing(pk, mat, 4.0, tuple(c))
        mesh = None
        for gas in gases:
            sol = solve_cube(geom, ConditionGrid(temps, press, gas), CubeOptions(), mat, mesh=mesh)
            mesh = sol.problem.mesh
            cases = [dataclasses.asdict(k) for k in sol.result.cases]
            out[gas]["cubes"].append({"cases": cases})
            print(gas, [round(k.k_sg_W_mK, 5) for k in sol.result.cases], flush=True)
    for gas in gases:
        stats = []
        for n, (T, P) in enumerate((T, P) for T in temps for P in press):
            rows = [cube["cases"][n] for cube in out[gas]["cubes"]]
            st = {"temperature_K": T, "pressure_Pa": P, "n_cubes": len(rows)}
            for k in ("k_sg_W_mK", "k_s_W_mK", "k_g_W_mK"):
                v = np.array([row[k] for row in rows])
                st[k] = float(v.mean())
                st[k.replace("_W_mK", "_std_W_mK")] = float(v.std(ddof=1))
            stats.append(st)
        out[gas]["statistics"] = stats
    with open(args.out, "w") as fh:
        json.dump(out, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
