"""Speed and memory of the thermal network (particlebed.network) from the paper bed to 10^6 spheres.

    python benchmarks/network_scale.py PACKING --tiles 2x3 12x12 37x37

Large beds are made by tiling the poured bed side by side in x and y (``--tiles NxM``: N x M
copies, the box grown to N Lx x M Ly; the copies meet where the side walls were, so the seams
are two wall layers face to face rather than bulk). Each size runs in its own process, so that its
peak resident memory (ru_maxrss) is its own. Per size: the set-up (pairs, necks,
Voronoi faces, the near-contact table, bulk and profile shares, the solid-only solve, the first
condition's conductances and the AMG hierarchy) and, per condition, the pair conductances and
the Kirchhoff solve for heat along z; wall and process CPU seconds (the machine may be shared:
the load average at the end is printed too). Prints one JSON line per size.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

from particlebed.network import ConditionGrid, NetworkOptions


def tiled(packing, nx: int, ny: int):
    """``nx`` x ``ny`` copies of ``packing`` side by side in x and y."""
    from particlebed.structure.packing import Packing

    lx, ly, lz = packing.box_m
    shifts = np.array([[i * lx, j * ly, 0.0] for i in range(nx) for j in range(ny)])
    x = (packing.positions_m[None, :, :] + shifts[:, None, :]).reshape(-1, 3)
    r = np.tile(packing.radii_m, nx * ny)
    return Packing(x, r, (nx * lx, ny * ly, lz))


def one(path: str, tiles: str, conditions: int) -> dict:
    from particlebed.io.packing import read_packing
    from particlebed.network import network_conductivity
    from particlebed.network.api import estimate_memory_bytes

    nx, ny = (int(v) for v in tiles.lower().split("x"))
    t0 = time.perf_counter()
    pk = tiled(read_packing(path), nx, ny)
    t_read = time.perf_counter() - t0
    temps = (300.15, 573.15, 973.15)[:conditions]
    t1 = time.perf_counter()
    grid = ConditionGrid(temps, (101325.0,))
    r = network_conductivity(pk, grid, NetworkOptions(directions="z", keep_fields=False))
    wall = time.perf_counter() - t1
    per = r.timings_s["conditions_s"]
    return {
        "tiles": tiles,
        "spheres": r.n_spheres,
        "pairs": r.n_pairs,
        "contacts": r.n_contacts,
        "read_tile_s": round(t_read, 2),
        "gas_properties_s": round(r.timings_s["gas_properties_s"], 2),
        "setup_s": round(r.timings_s["setup_s"], 2),
        "setup_cpu_s": round(r.timings_s["setup_cpu_s"], 2),
        "pairs_s": round(r.timings_s["pairs_s"], 2),
        "regions_s": round(r.timings_s["regions_s"], 2),
        "solid_solve_s": round(r.timings_s["solid_s"], 2),
        "hierarchy_s": round(r.timings_s["hierarchy_s"], 2),
        "per_condition_s": [round(t, 2) for t in per],
        "per_condition_cpu_s": [round(t, 2) for t in r.timings_s["conditions_cpu_s"]],
        "solver": r.cases[0].solver,
        "iterations": r.cases[0].iterations,
        "total_s": round(wall, 2),
        "k_sg_27C_W_mK": round(r.cases[0].k_sg_W_mK, 5),
        "k_sg_bulk_27C_W_mK": round(r.cases[0].k_sg_bulk_W_mK, 5),
        "flux_imbalance": r.flux_imbalance,
        "peak_rss_GB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6, 2),
        "memory_estimate_GB": round(estimate_memory_bytes(pk, 0.5) / 1e9, 2),
        "load_average_1min": os.getloadavg()[0],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("packing", help="a poured bed (CSV or dump)")
    ap.add_argument("--tiles", nargs="+", default=["1x1", "5x5", "15x15"])
    ap.add_argument("--conditions", type=int, default=3, help="temperatures at 760 Torr (1-3)")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one is not None:
        print(json.dumps(one(a.packing, a.one, a.conditions)))
        return
    for n in a.tiles:
        cmd = [sys.executable, __file__, a.packing, "--one", n]
        cmd += ["--conditions", str(a.conditions)]
        p = subprocess.run(cmd, capture_output=True, text=True)
        line = p.stdout.strip().splitlines()[-1] if p.stdout.strip() else p.stderr[-500:]
        print(line, flush=True)


if __name__ == "__main__":
    main()
