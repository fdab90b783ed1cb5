"""Stiffness-scaling validation: bulk density and coordination number against the softening
factor, for the cohesion rescaling rules, and against the time step (docs/dem.md).

    python benchmarks/softening.py --diameter 330e-6 --factors 300 1000 3000 --rule energy
    python benchmarks/softening.py --diameter 23e-6 --factors 1000 --particles 1000 \
        --box 8 8 12 --max-settle-chunks 10 --dt-fractions 0.1 0.2 --seeds 32452843 7 11
"""

import argparse
import json

from particlebed.dem import PackingConfig, pour
from particlebed.structure import analyze_packing


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--diameter", type=float, default=330e-6)
    ap.add_argument("--factors", type=float, nargs="+", default=[300.0, 1000.0, 3000.0])
    ap.add_argument("--rule", default="energy")
    ap.add_argument("--particles", type=int, default=1200)
    ap.add_argument("--box", type=float, nargs=3, default=[8.0, 8.0, 16.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--speed-tolerance", type=float, default=1e-3, help="settled below, m/s")
    ap.add_argument("--dt-fractions", type=float, nargs="+", default=[0.1], help="of t_Rayleigh")
    ap.add_argument("--max-settle-chunks", type=int, default=40)
    ap.add_argument("--json-out", help="also write the rows to this JSON file")
    args = ap.parse_args()
    rows = []
    for s, dt_fraction, seed in (
        (s, f, seed) for s in args.factors for f in args.dt_fractions for seed in args.seeds
    ):
        cfg = PackingConfig(
            diameter_m=args.diameter,
            n_particles=args.particles,
            box_D=tuple(args.box),
            softening=s,
            cohesion_rule=args.rule,
            seed=seed,
            speed_tolerance_m_s=args.speed_tolerance,
            dt_fraction=dt_fraction,
            max_settle_chunks=args.max_settle_chunks,
        )
        res = pour(cfg, progress=False)
        rep = analyze_packing(res.packing)
        rows.append(
            dict(
                softening=s,
                dt_fraction=dt_fraction,
                seed=seed,
                rule=args.rule,
                bulk=rep.bulk_packing_density,
                bed=rep.bed_packing_density,
                cn=rep.coordination_number,
                max_overlap_D=rep.max_overlap_D,
                steps=res.steps,
                wall_s=res.wall_time_s,
            )
        )
        print(json.dumps(rows[-1]), flush=True)
        if args.json_out:
            with open(args.json_out, "w") as fh:
                json.dump(rows, fh, indent=1)
    print(
        "| softening | dt / t_R | seed | rule | bulk density | bed density | CN | max overlap (D) "
        "| steps | wall (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['softening']:g} | {r['dt_fraction']:g} | {r['seed']} | {r['rule']} | "
            f"{r['bulk']:.4f} | {r['bed']:.4f} | {r['cn']:.3f} | {r['max_overlap_D']:.4f} | "
            f"{r['steps']} | {r['wall_s']:.0f} |"
        )


if __name__ == "__main__":
    main()
