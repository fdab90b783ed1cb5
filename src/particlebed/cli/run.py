"""`particlebed run CONFIG.toml` and `particlebed reproduce`: the end-to-end study."""

import argparse
import time
from dataclasses import replace
from pathlib import Path

from particlebed.errors import ParameterError

TORR = 101325.0 / 760.0
PAPER_T_C = (27, 100, 220, 300, 420, 500, 700)
PAPER_P_TORR = (20, 100, 760)
PAPER_D = (23e-6, 67e-6, 330e-6)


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


def _finish(out: Path, rows, structures, measurements, timings, notes) -> None:
    from particlebed.report import write_report
    from particlebed.study import deviation, write_results
    from particlebed.visuals import study as fig
    from particlebed.visuals.structure import plot_profiles

    write_results(rows, out)
    figures = []
    fig.plot_k_vs_temperature(rows, out / "fig4_k_vs_T.png", measurements)
    figures.append("fig4_k_vs_T.png")
    temps = [
        t for t in (300.15, 493.15, 693.15) if any(abs(r["temperature_K"] - t) < 1e-6 for r in rows)
    ]
    fig.plot_k_vs_pressure(rows, out / "fig4_k_vs_P.png", temps or None)
    figures.append("fig4_k_vs_P.png")
    if any(abs(r["pressure_Pa"] - 101325.0) < 1 for r in rows):
        fig.plot_contributions(rows, out / "fig6_contributions.png")
        figures.append("fig6_contributions.png")
    dev = deviation(rows, measurements) if measurements else []
    if dev:
        fig.plot_deviation(dev, out / "fig5_deviation.png")
        figures.append("fig5_deviation.png")
    for pack in sorted(out.glob("packing_*/summary.json")):
        from particlebed.io.packing import read_csv
        from particlebed.structure import analyze_packing

        rep = analyze_packing(read_csv(pack.parent / "packing.csv"))
        name = f"fig2_profiles_{pack.parent.name}.png"
        plot_profiles(rep, out / name)
        figures.append(name)
    write_report(out, rows, structures, figures, notes, timings, dev)


def run(args: argparse.Namespace) -> int:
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
    _finish(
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
    from particlebed.dem import PackingConfig
    from particlebed.study import StudyConfig, run_study

    out = Path(args.out)
    measurements = _measurements(args.measurements)
    temps = tuple(t + 273.15 for t in ((27, 220, 420) if args.quick else PAPER_T_C))
    press = tuple(p * TORR for p in PAPER_P_TORR)
    t0 = time.perf_counter()
    rows, structures, timings = [], {}, {}
    for d in PAPER_D:
        if args.quick:
            dem = PackingConfig(
                diameter_m=d,
                n_particles=1000,
                box_D=(8.0, 8.0, 12.0),
                speed_tolerance_m_s=1e-3,
                max_settle_chunks=10,
            )
            study = StudyConfig(
                diameter_m=d,
                temperatures_K=temps,
                pressures_Pa=press,
                edge_D=3.0,
                sc_cells=2,
                resolution="quick",
            )
        else:
            # settled by KE (as the deck) or when nothing moves faster than 1 % of the inflow
            # speed: cohesive 23 um beds otherwise ring on until the chunk cap
            dem = PackingConfig(diameter_m=d, speed_tolerance_m_s=1e-3)
            study = StudyConfig(diameter_m=d, temperatures_K=temps, pressures_Pa=press)
        res = run_study(study, dem, out / f"D{d * 1e6:.0f}um")
        rows += res.rows
        structures[d] = res.structures
        for k, v in res.timings_s.items():
            timings[f"{k}_{d * 1e6:.0f}um"] = v
    timings["total"] = time.perf_counter() - t0
    notes = [
        "quick: 1000-particle 8 x 8 x 12 D beds, 3 D cubes, 2-cell SC, quick meshes"
        if args.quick
        else "full: paper boxes (4500 particles), 4 D cubes, 4-cell SC",
        "k_s from the solid-only solve (see docs/conduction.md on the 0.01 Torr variant)",
        "measured packing densities are the paper's Table 2; no measured k is shipped",
    ]
    _finish(out, rows, structures, measurements, timings, notes)
    print(f"wrote {out}/results.csv and report.md ({len(rows)} rows, {timings['total']:.0f} s)")
    return 0
