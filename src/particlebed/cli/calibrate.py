"""`particlebed calibrate`: cohesion a (and b over several sizes) from target bulk densities."""

import argparse
import sys
from pathlib import Path

from particlebed.cli.common import add_json_option, emit
from particlebed.config import build_section, list_of
from particlebed.errors import ParameterError, check_range
from particlebed.units import parse_integer, parse_length, parse_number


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "calibrate", help="find the cohesion k_c = a D^-b that gives a target bulk density"
    )
    p.add_argument(
        "--diameter",
        "-D",
        required=True,
        help="diameter(s), comma-separated, e.g. 23um,67um; a bare number is m",
    )
    p.add_argument(
        "--target-density",
        required=True,
        help="target bulk packing density per diameter, 0.3 to 0.64, comma-separated",
    )
    p.add_argument("--cohesion-a", help="start value of a, J/m^(3-b) (default 0.25)")
    p.add_argument("--cohesion-b", help="b, fixed for one size (default 2)")
    p.add_argument(
        "--tolerance",
        default="0.01",
        help="accepted |density - target|, 1e-4 to 0.1 (default 0.01)",
    )
    p.add_argument(
        "--max-runs", default="8", help="short DEM runs per size, an integer >= 2 (default 8)"
    )
    p.add_argument("--particles", "-N", help="spheres per run, an integer (default 1200)")
    p.add_argument("--box", nargs=3, help="box edges in particle diameters (default 8 8 16)")
    p.add_argument("--softening", help="E_dem = E / softening (default 1000)")
    p.add_argument("--seed", help="random seed, an integer >= 0 (default 32452843)")
    p.add_argument(
        "--solid",
        default="silica",
        help="built-in material (silica, alumina, bauxite) or TOML file (default silica)",
    )
    p.add_argument("--out", help="write calibration.json into this folder (default: none)")
    add_json_option(p, "print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from particlebed.calibrate import (
        CALIBRATION_SETUP,
        calibrate_cohesion,
        calibrate_cohesion_sizes,
        short_run,
    )
    from particlebed.dem import PackingConfig
    from particlebed.io.atomic import write_json
    from particlebed.physics.solid import load_material

    diameters = list_of(parse_length)(args.diameter, "diameter")
    targets = list_of(parse_number)(args.target_density, "target_density")
    if len(targets) != len(diameters):
        raise ParameterError(
            "target_density", args.target_density, f"one value per diameter ({len(diameters)})"
        )
    for t in targets:
        check_range("target_density", t, 0.3, 0.64)
    mat = load_material(args.solid)

    def make_config(d: float) -> PackingConfig:
        return build_section(
            PackingConfig,
            CALIBRATION_SETUP,
            {
                "diameter_m": d,
                "n_particles": args.particles,
                "box_D": args.box,
                "cohesion_a": args.cohesion_a,
                "cohesion_b": args.cohesion_b,
                "softening": args.softening,
                "seed": args.seed,
            },
            "calibrate",
        )

    configs = {d: make_config(d) for d in diameters}  # every input checked before any run
    if args.out is not None:  # --out "" is refused, not taken as "not given"
        from particlebed.io.paths import check_output_dir

        check_output_dir(args.out, "out")
    options = dict(
        tolerance=check_range("tolerance", parse_number(args.tolerance, "tolerance"), 1e-4, 0.1),
        max_runs=int(check_range("max_runs", parse_integer(args.max_runs, "max_runs"), 2, 1000)),
        measure=short_run(mat),
        progress=lambda r: print(
            f"  a = {r.cohesion_a:.4g}, b = {r.cohesion_b:g}: bulk density "
            f"{r.bulk_packing_density:.4f}, CN {r.coordination_number:.2f} "
            f"({r.wall_time_s:.0f} s)",
            file=sys.stderr,
            flush=True,
        ),
    )
    if len(diameters) == 1:
        d = diameters[0]
        result = calibrate_cohesion(targets[0], configs[d], **options)
        data = result.to_dict()
        shown = {
            k: data[k]
            for k in (
                "cohesion_a",
                "cohesion_b",
                "cohesion_energy_density_J_m3",
                "density_reached",
                "converged",
            )
        }
    else:
        fit = calibrate_cohesion_sizes(
            dict(zip(diameters, targets, strict=True)), configs.__getitem__, **options
        )
        data = fit.to_dict()
        shown = {"cohesion_a": fit.cohesion_a, "cohesion_b": fit.cohesion_b}
        for r in fit.per_size:
            shown[f"density_reached_{r.diameter_m * 1e6:.0f}um"] = r.density_reached
    from particlebed.provenance import provenance

    data["provenance"] = provenance()  # versions and threads (the pours do not depend on them)
    if args.out:
        write_json(Path(args.out) / "calibration.json", data)
    emit(data if args.json else shown, args.json, "Calibrated cohesion")
    return 0
