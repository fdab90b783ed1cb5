"""`particlebed run CONFIG.toml` and `particlebed reproduce`: the end-to-end study."""

import argparse
import time
from dataclasses import replace
from pathlib import Path

from particlebed.errors import ParameterError
from particlebed.units import parse_number


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="one bed: packing, cubes, k_sg, k_s, k_g, k_r, k_eff over T, P")
    p.add_argument("config", help="TOML with [bed], [conditions], [conduction], [dem]")
    p.add_argument("--out", default="run_out", help="output folder (default run_out)")
    p.add_argument("--measurements", help="CSV diameter_m,temperature_K,pressure_Pa,k_W_mK")
    p.add_argument("--seeds", default="1", help="independent DEM seeds (mean and std)")
    p.set_defaults(func=run)
    r = sub.add_parser("reproduce", help="the paper's study: three sizes, DEM and SC, T x P grid")
    r.add_argument("--out", default="reproduce_out")
    r.add_argument("--quick", action="store_true", help="small beds, coarse meshes, fewer T")
    r.add_argument("--measurements", help="CSV diameter_m,temperature_K,pressure_Pa,k_W_mK")
    r.add_argument(
        "--polydisperse", action="store_true", help="also the paper's S4 size distributions"
    )
    r.add_argument(
        "--workers",
        default="auto",
        help="beds run in parallel processes (default auto: one per core, at most one per bed)",
    )
    r.add_argument("--dask", metavar="ADDRESS", help="run the beds on this Dask scheduler")
    r.set_defaults(func=run_reproduce)


def _measurements(path: str | None) -> list[dict] | None:
    if not path:
        return None
    from particlebed.io.table import read_columns

    cols = read_columns(path)
    need = ("diameter_m", "temperature_K", "pressure_Pa", "k_W_mK")
    missing = [c for c in need if c not in cols]
    if missing:
        raise ParameterError("measurements", path, "CSV columns " + ", ".join(need))
    n = len(cols["k_W_mK"])
    return [{k: float(cols[k][i]) for k in cols} for i in range(n)]


def run(args: argparse.Namespace) -> int:
    from particlebed.report import write_study_outputs
    from particlebed.study import load_study, run_study, with_seed

    study, dem = load_study(args.config)
    measurements = _measurements(args.measurements)
    n_seeds = int(float(args.seeds))
    if not 1 <= n_seeds <= 100:
        raise ParameterError("seeds", args.seeds, ">= 1 and <= 100")
    out = Path(args.out)
    t0 = time.perf_counter()
    rows, structures, timings = [], {}, {}
    for k in range(n_seeds):
        res = run_study(
            study
            if k == 0
            else replace(study, structures=tuple(s for s in study.structures if s == "dem")),
            with_seed(dem, dem.seed + k),
            out,
        )
        rows += res.rows
        for key, v in res.timings_s.items():
            timings[key] = timings.get(key, 0.0) + v
        structures.setdefault(study.diameter_m, {}).update(res.structures)
    timings["total"] = time.perf_counter() - t0
    notes = [
        f"{n_seeds} DEM seed(s) from {dem.seed}",
        f"mesh resolution {study.resolution}",
        f"k_s from vacuum = {study.vacuum}",
    ]
    write_study_outputs(
        out, _seed_stats(rows) if n_seeds > 1 else rows, structures, measurements, timings, notes
    )
    print(
        f"wrote {out}/results.csv, results.json, report.md ({len(rows)} rows, "
        f"{timings['total']:.0f} s)"
    )
    return 0


def _seed_stats(rows: list[dict]) -> list[dict]:
    """Mean over seeds per (structure, D, T, P), with *_std columns."""
    import numpy as np

    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(
            (r["structure"], r["diameter_m"], r["temperature_K"], r["pressure_Pa"]), []
        ).append(r)
    out = []
    for g in groups.values():
        m = dict(g[0])
        for k in (
            "packing_density",
            "coordination_number",
            "k_sg_W_mK",
            "k_s_W_mK",
            "k_g_W_mK",
            "k_eff_W_mK",
        ):
            v = np.array([r[k] for r in g])
            m[k] = float(v.mean())
            m[k.replace("_W_mK", "") + "_std" + ("_W_mK" if k.endswith("_W_mK") else "")] = (
                float(v.std(ddof=1)) if len(v) > 1 else 0.0
            )
        m["n_seeds"] = len(g)
        out.append(m)
    return out


def run_reproduce(args: argparse.Namespace) -> int:
    from particlebed.report import write_study_outputs
    from particlebed.reproduce import reproduce

    measurements = _measurements(args.measurements)
    res = reproduce(
        args.out,
        quick=args.quick,
        polydisperse=args.polydisperse,
        workers=None if args.workers == "auto" else int(parse_number(args.workers, "workers")),
        dask_address=args.dask,
    )
    write_study_outputs(args.out, res.rows, res.structures, measurements, res.timings_s, res.notes)
    print(
        f"wrote {args.out}/results.csv and report.md ({len(res.rows)} rows, "
        f"{res.timings_s['total']:.0f} s)"
    )
    return 0
