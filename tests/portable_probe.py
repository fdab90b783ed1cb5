"""Run by tests/test_portable.py in a fresh process (so that the environment chooses numba's
target CPU, OpenBLAS' kernels and glibc's code paths): prints one JSON line of digests.

    python tests/portable_probe.py pour|cube|network
"""

import hashlib
import json
import sys


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def pour() -> dict:
    """A short pour (150 spheres, 30 ms of fall) on 1 and on 2 numba threads."""
    import numba

    from particlebed.dem import PackingConfig, PourSimulation

    cfg = PackingConfig(
        diameter_m=330e-6, n_particles=150, box_D=(5, 5, 12), insertion="cloud", max_time_s=0.03
    )
    out = {}
    for threads in (1, 2):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        pk = PourSimulation(cfg).run(progress=False).packing
        out[f"threads_{threads}"] = _digest(pk.positions_m, pk.radii_m)
    return out


def cube() -> dict:
    """A coarse simple-cubic cell: its mesh, and k at two conditions (the solid-only solve, the
    Knudsen gas model, the subgrid contacts' inner problems and CG all take part), solved on 1
    and on 2 numba threads."""
    import gmsh
    import numba

    from particlebed.conduction import ConditionGrid
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.conduction.mesh import RESOLUTIONS, build_mesh
    from particlebed.conduction.study import cube_conductivity
    from particlebed.physics.solid import silica

    mat = silica()
    geom = lattice_cube("sc", 330e-6, mat, 1)
    mesh = build_mesh(geom, RESOLUTIONS["quick"].scaled(4.0))
    k = {}
    for threads in (1, 2):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        grid = ConditionGrid((300.15, 800.0), (2666.0,))
        result, _ = cube_conductivity(geom, mat, grid, mesh=mesh)
        k[threads] = [float.hex(v) for c in result.cases for v in (c.k_sg_W_mK, c.k_s_W_mK)]
    return {
        "gmsh": gmsh.__version__,
        "mesh": _digest(mesh.tets, mesh.points),
        "k": k[1],
        "k_on_2_threads": k[2],
    }


def network() -> dict:
    """The thermal network of a 10 x 10 x 10 SC lattice (1000 spheres: a multilevel AMG
    hierarchy) at two conditions, heat along z."""
    from particlebed.network import network_conductivity
    from particlebed.physics.solid import silica
    from particlebed.structure.lattice import lattice_packing

    bed = lattice_packing("sc", 330e-6, (10, 10, 10))
    r = network_conductivity(bed, silica(), "N2", (300.15, 973.15), 2666.0, directions="z")
    k = [float.hex(v) for c in r.cases for v in (c.k_sg_W_mK, c.k_sg_bulk_W_mK, c.k_s_W_mK)]
    return {"k": k, "solver": r.cases[0].solver}


if __name__ == "__main__":
    print(json.dumps({"pour": pour, "cube": cube, "network": network}[sys.argv[1]]()))
