"""Seconds from the start of the process to a cube's first k_eff (issue 13's "first condition"
target: geometry, mesh, assembly and the first solve, with the start-up), measured from the
outside of every stage rather than summed from their timings.

    python benchmarks/first_k_eff.py runs/p330/packing.csv
    python benchmarks/first_k_eff.py runs/full4/D23um/packing_23um_s32452843/packing.csv --edge 4

Prints the time of the first condition (27 C, 20 Torr by default) and the stages' own timings;
their sum leaves out the start-up (imports, the cube's neck fit) and the untimed work between
the stages (the gas elements' pore sizes, the mesh's checks). Run it alone on the machine.
"""

import time

_START = time.perf_counter()

import argparse  # noqa: E402

from particlebed.conduction.api import conductivity  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("packing")
    ap.add_argument("--edge", type=float, default=4.0, help="cube edge (D)")
    ap.add_argument("--temperature", type=float, default=300.15, help="K")
    ap.add_argument("--pressure", type=float, default=2666.45, help="Pa")
    args = ap.parse_args()
    stamps: list[float] = []

    def on_case(case) -> None:
        stamps.append(time.perf_counter() - _START)

    result = conductivity(
        args.packing,
        "silica",
        "N2",
        (args.temperature,),
        (args.pressure,),
        edge_D=args.edge,
        on_case=on_case,
    )
    timings = {k: round(v, 1) for k, v in result.timings_s.items()}
    stages = sum(timings[k] for k in ("geometry", "mesh", "extract", "assembly", "solves"))
    print(f"cube: {args.edge:g} D of {args.packing}, {result.n_elements} tetrahedra")
    print(f"k_sg = {result.cases[0].k_sg_W_mK:.5g} W/m K")
    print(f"first k_eff after {stamps[0]:.1f} s ({stamps[0] / 60:.2f} min; target 2 min)")
    print(f"stage timings {timings}: {stages:.1f} s summed")


if __name__ == "__main__":
    main()
