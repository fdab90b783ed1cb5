"""What the stubbed `run` tests share (test_cubes.py, test_study_network.py): a tiny study, the
bed that stands in for its pour, and the pour and mesh stubs. Each test file stubs the FEM
solve its own way. And the tiny `reproduce` of test_dask.py and test_reproduce.py."""

import types

import numpy as np

from particlebed.structure import Packing

D = 330e-6

#: One bed, the smallest of tests/test_study.py (260 particles poured as a cloud, a 1.5 D cube,
#: quick meshes; a 1 D cube), one condition: two tasks (its DEM cube and its SC cell); keyword
#: arguments of particlebed.reproduce.reproduce.
TINY_REPRODUCE = dict(
    quick=True,
    diameters=(330e-6,),
    dem_overrides={
        "n_particles": 260,
        "box_D": (6.0, 6.0, 10.0),
        "insertion": "cloud",
        "max_settle_chunks": 6,
    },
    study_overrides={"edge_D": 1.0, "temperatures_K": (300.15,), "pressures_Pa": (101325.0,)},
    progress=False,
)

#: Two pressures, DEM and SC, 1.2 D cubes: 2 x 2 x 3 cubes fit in :func:`grid_bed`.
TINY_STUDY = """
[bed]
diameter_m = "330um"
gas = "N2"
[conditions]
temperatures_K = ["27C"]
pressures_Pa = ["20torr", "760torr"]
[conduction]
structures = ["dem", "sc"]
edge_D = 1.2
sc_cells = 1
vacuum_row = true
[dem]
n_particles = 441
box_D = [7, 7, 12]
"""


def grid_bed() -> Packing:
    """A jittered 7 x 7 x 9 grid of touching spheres of D in a 7 x 7 x 12 D box (a bulk of
    3 x 3 x 5 spheres)."""
    g = np.stack(np.meshgrid(np.arange(7), np.arange(7), np.arange(9), indexing="ij"), -1)
    x = (g.reshape(-1, 3) + 0.5) * D
    x = x + np.random.default_rng(3).uniform(-0.02, 0.02, x.shape) * D
    return Packing(x, np.full(len(x), D / 2), (7 * D, 7 * D, 12 * D))


def stub_services(bulk_packing_density: float, solver, network=None):
    """The :class:`~particlebed.study.StudyServices` of a run without a pour or a mesh: the
    pour writes :func:`grid_bed` (with this bulk density in its summary), every 'mesh' has 7
    elements and is stored as a marker file, every cube is solved by ``solver`` (the signature
    of ``cube_conductivity``), the network by ``network`` (None: the real one)."""
    from particlebed.conduction.pipeline import CubePipeline
    from particlebed.io.atomic import write_json
    from particlebed.io.packing import write_csv
    from particlebed.study import StudyServices

    def pour(dem_config, out, material=None, progress=None, announce=None, note=None):
        folder = out / f"packing_330um_s{dem_config.seed}"
        if not (folder / "summary.json").is_file():
            folder.mkdir(parents=True)
            write_csv(grid_bed(), folder / "packing.csv")
            density = {"bulk_packing_density": bulk_packing_density, "bed_packing_density": 0.5}
            pour = {"seed": dem_config.seed, "parameters": {"diameter_m": dem_config.diameter_m}}
            write_json(folder / "summary.json", {**density, **pour, "coordination_number": 5.0})
        return folder

    cube = CubePipeline(
        mesher=lambda geom, res, **_: types.SimpleNamespace(n_elements=7),
        load_mesh=lambda path, key: None,
        save_mesh=lambda mesh, path, key: path.write_text(key),
        solver=solver,
    )
    return StudyServices(pour=pour, cube=cube, network=network)
