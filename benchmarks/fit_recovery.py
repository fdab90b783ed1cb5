"""Synthetic recovery, speed and model error of `particlebed fit` (docs/fit.md, BENCHMARKS.md).

    python benchmarks/fit_recovery.py network --packing PACKING [--seeds 20]
    python benchmarks/fit_recovery.py fem [--seeds 20] [--resolution quick]

``network``: data made by the network of PACKING (a DEM bed; default an 8-cell SC block) at
known parameters (TRUTH) on 12 points (27/400/700 C x 0.01/20/100/760 Torr) with 2 % noise,
fitted with the same network, one fit per noise seed: seconds and model solves per fit, and
how often each parameter's 95 % interval (profile-checked) holds the truth.

``fem``: the same with the FEM cube of the SC cell (meshed once), then the FEM's noise-free
data fitted with the network of an SC block: how far the network's parameters lie from the
truth (its model error, not noise).
"""

import argparse
import time

TORR = 101325.0 / 760.0
TRUTH = {"accommodation": 0.7, "work_of_adhesion_J_m2": 0.15, "emissivity": 0.6}
POINTS = [(t + 273.15, p * TORR) for t in (27, 400, 700) for p in (0.01, 20, 100, 760)]


def recovery(model, seeds: int, profile: bool = True, first: int = 0) -> dict:
    from particlebed.fit import fit, synthetic_measurements

    hits = {n: 0 for n in TRUTH}
    times, solves = [], []
    for seed in range(first, first + seeds):
        data = synthetic_measurements(model, POINTS, TRUTH, 0.02, seed)
        n0 = model.n_solves
        t0 = time.perf_counter()
        res = fit(data, model, profile=profile)
        times.append(time.perf_counter() - t0)
        solves.append(model.n_solves - n0)
        for n, p in res.parameters.items():
            hits[n] += bool(p.identified and p.ci95_low <= TRUTH[n] <= p.ci95_high)
        print(f"  seed {seed}: {res} ({times[-1]:.1f} s, {solves[-1]} solves)", flush=True)
    print(
        f"  {seeds} fits: {sum(times) / seeds:.2f} s and {sum(solves) / seeds:.0f} solves per "
        f"fit (max {max(times):.2f} s); truth inside the 95 % interval: "
        + ", ".join(f"{n} {h}/{seeds}" for n, h in hits.items())
    )
    return hits


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("model", choices=("network", "fem"))
    ap.add_argument("--packing", help="network: the bed (default an 8-cell SC block of 330 um)")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0, help="noise seeds from this one on")
    ap.add_argument("--resolution", default="quick", help="fem: mesh resolution")
    args = ap.parse_args()
    from particlebed.fit import NetworkFitModel, fit, synthetic_measurements
    from particlebed.structure.lattice import lattice_packing

    sc_block = lattice_packing("sc", 330e-6, (8, 8, 8))
    if args.model == "network":
        source = args.packing or sc_block
        t0 = time.perf_counter()
        model = NetworkFitModel(source)
        print(
            f"network of {args.packing or 'an 8-cell SC block'}: {model.packing.n_particles} "
            f"spheres ({time.perf_counter() - t0:.2f} s to read)"
        )
        model.evaluate(POINTS, TRUTH)  # CoolProp's tables and the first solve, once
        recovery(model, args.seeds, first=args.first_seed)
        return
    from particlebed.conduction import LatticeSpec
    from particlebed.conduction.options import CubeOptions
    from particlebed.fit import FemFitModel

    t0 = time.perf_counter()
    fem = FemFitModel(
        LatticeSpec("sc", 330e-6), "silica", "N2", CubeOptions(resolution=args.resolution)
    )
    print(
        f"FEM SC cell ({args.resolution}): meshed in {time.perf_counter() - t0:.1f} s, "
        f"{fem.mesh.n_elements} tetrahedra"
    )
    if args.seeds > 0:  # --seeds 0: the model error alone
        recovery(fem, args.seeds, first=args.first_seed)
    clean = synthetic_measurements(fem, POINTS, TRUTH, 0.0)
    clean = [type(m)(**{**m.to_dict(), "k_std_W_mK": 0.02 * m.k_W_mK}) for m in clean]
    res = fit(clean, NetworkFitModel(sc_block))
    print("  FEM data (no noise) fitted with the network of an SC block:")
    for n, p in res.parameters.items():
        if p.identified:
            print(
                f"    {n}: {p.value:.4g} [{p.ci95_low:.4g}, {p.ci95_high:.4g}] against "
                f"{TRUTH[n]:g} ({(p.value - TRUTH[n]) / TRUTH[n]:+.1%})"
            )
        else:
            print(f"    {n}: not identified ({p.reason})")
    print(f"    chi2/dof {res.chi2_per_dof:.3g} with 2 % weights")


if __name__ == "__main__":
    main()
