"""k_sg and k_s against the cube's edge and position in one bed (issue 13 item 4, docs/study.md).

    python benchmarks/cube_size_position.py runs/full/D330um/packing_330um_s32452843/packing.csv \
        --edges 3 4 --positions 5 --resolution quick -T 27C -P 20torr,760torr --json out.json

For each edge, ``--positions`` cubes of the bed: non-overlapping ones from
:func:`particlebed.conduction.geometry.cube_centres` (the middle-most first, then spread over
the bed: the cubes ``--cubes N`` averages) where that many fit, otherwise the middle cube and
cubes shifted from it by +-1 D along x, y and z (these overlap; the table says so). Every cube
is meshed and solved on its own (``conduction.conductivity``); the table gives each cube's k_s
and k_sg and, per edge, the mean, the sample standard deviation and the spread in per cent of
the mean.
"""

import argparse
import json
import time

import numpy as np

from particlebed.conduction import conductivity
from particlebed.conduction.geometry import cube_centres
from particlebed.errors import MeshError, ParameterError, SolverError
from particlebed.io.packing import read_csv
from particlebed.units import parse_pressure, parse_temperature


def positions(packing, edge: float, n: int) -> tuple[np.ndarray, bool]:
    """(n x 3 centres in m, overlapping?)."""
    try:
        return cube_centres(packing, edge, n), False
    except ParameterError:
        pass
    d = packing.mean_diameter_m
    middle = cube_centres(packing, edge, 1)[0]
    steps = [np.zeros(3)] + [s * np.eye(3)[k] for k in range(3) for s in (1.0, -1.0)]
    return np.array([middle + d * s for s in steps[:n]]), True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("packing")
    ap.add_argument("--edges", type=float, nargs="+", default=[3.0, 4.0, 5.0, 6.0])
    ap.add_argument("--positions", type=int, default=5)
    ap.add_argument("--resolution", default="quick")
    ap.add_argument("-T", "--temperature", default="27C")
    ap.add_argument("-P", "--pressure", default="20torr,760torr")
    ap.add_argument("--json")
    args = ap.parse_args()
    temps = [parse_temperature(t) for t in args.temperature.split(",")]
    press = [parse_pressure(p) for p in args.pressure.split(",")]
    pk = read_csv(args.packing)
    out = []
    head = " | ".join(
        f"k_sg {t - 273.15:.0f} C, {p * 760 / 101325:.0f} Torr" for t in temps for p in press
    )
    print(f"| edge (D) | cube | centre (D) | spheres | tets | time (s) | k_s | {head} |")
    print("|---" * (6 + len(temps) * len(press)) + "|")
    for edge in args.edges:
        centres, overlap = positions(pk, edge, args.positions)
        ks, ksg = [], []
        for c, centre in enumerate(centres):
            t0 = time.perf_counter()
            where = np.round(centre / pk.mean_diameter_m, 2).tolist()
            try:
                r = conductivity(
                    pk,
                    temperatures_K=temps,
                    pressures_Pa=press,
                    edge_D=edge,
                    centre_m=tuple(centre),
                    resolution=args.resolution,
                )
            except (MeshError, SolverError) as exc:  # not averaged: said in the table
                what = "mesh" if isinstance(exc, MeshError) else "solve"
                print(f"| {edge:g} | {c} | {where} | {what} failed: {exc} |", flush=True)
                continue
            dt = time.perf_counter() - t0
            ks.append(r.cases[0].k_s_W_mK)
            ksg.append([case.k_sg_W_mK for case in r.cases])
            row = " | ".join(f"{v:.4f}" for v in ksg[-1])
            print(
                f"| {edge:g} | {c}{' (overlaps)' if overlap and c else ''} | {where} | "
                f"{r.n_spheres} | {r.n_elements} | {dt:.0f} | {ks[-1]:.5f} | {row} |",
                flush=True,
            )
            out.append(
                {
                    "edge_D": edge,
                    "cube": c,
                    "centre_m": centre.tolist(),
                    "overlap": overlap,
                    "time_s": dt,
                    **r.to_dict(),
                }
            )
        ks, ksg = np.array(ks), np.array(ksg)
        if len(ks) < 2:  # no spread from one cube (or none)
            continue
        spread = " | ".join(
            f"{m:.4f} +- {s:.4f} ({100 * s / m:.1f} %)"
            for m, s in zip(ksg.mean(0), ksg.std(0, ddof=1), strict=True)
        )
        print(
            f"| {edge:g} | mean +- std | | | | | {ks.mean():.5f} +- {ks.std(ddof=1):.5f} "
            f"({100 * ks.std(ddof=1) / ks.mean():.1f} %) | {spread} |",
            flush=True,
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
