"""Conduction solver against closed forms and independent analytic results."""

import json

import numpy as np
import pytest

from particlebed.cli.main import main
from particlebed.conduction import ConditionGrid, CubeOptions
from particlebed.conduction.geometry import lattice_cube, set_necks
from particlebed.conduction.mesh import MeshResolution, build_layered_mesh, build_mesh
from particlebed.conduction.solver import ConductionProblem
from particlebed.physics.bed_models import rayleigh_simple_cubic


@pytest.fixture(scope="module")
def layered():
    return ConductionProblem(build_layered_mesh(1.0, 0.4, 0.15))


@pytest.mark.parametrize("rk", [None, 0.05, 1.0, 20.0])
def test_slab_with_interface_resistance(layered, rk):
    """Two layers in series with a contact resistance: k = H / (h_s/k_s + R + h_g/k_g)."""
    ks, kg = 3.0, 0.2
    s = layered.solve(ks, kg, rk, rtol=1e-11)
    assert s.k_W_mK == pytest.approx(1.0 / (0.4 / ks + (rk or 0.0) + 0.6 / kg), rel=1e-9)
    assert s.flux_imbalance < 1e-8


def test_galerkin_initial_guess_from_earlier_solutions():
    """Across (k_s, k_g, R_K) the slab's exact solution lies in a three-dimensional space (the
    temperatures on both sides of the interface plus the fixed boundary data), so after three
    solves the Galerkin guess is the solution and CG has nothing left to do; the result is the
    closed form as before."""
    p = ConductionProblem(build_layered_mesh(1.0, 0.4, 0.15))
    for ks, kg, rk in [(3.0, 0.2, 0.05), (1.0, 0.5, 1.0), (2.0, 2.0, 0.3)]:
        p.solve(ks, kg, rk)
    s = p.solve(5.0, 0.1, 20.0)
    assert s.iterations <= 1
    assert s.k_W_mK == pytest.approx(1.0 / (0.4 / 5.0 + 20.0 + 0.6 / 0.1), rel=1e-9)


@pytest.mark.parametrize("kind", ["sc", "bcc"])
def test_one_lattice_cell_conducts_as_the_whole_array(kind):
    """The cube faces of a lattice cube lie on mirror planes of the lattice, so with adiabatic
    sides n^3 cells carry n^2 / n times the flow of one: k of 1 and 2 cells agree up to the
    discretisation (with gas and interface resistance, spheres not touching)."""
    ks = []
    for cells in (1, 2):
        geom = lattice_cube(kind, 1.0, None, cells, gap_D=0.2)
        m = build_mesh(geom, MeshResolution(far_size_D=0.16, gas_size_D=None))
        ks.append(ConductionProblem(m).solve(10.0, 1.0, 0.05).k_W_mK)
    assert ks[1] == pytest.approx(ks[0], rel=0.01)


def test_dilute_sc_array_matches_rayleigh():
    """Non-touching SC array, f = 0.155, ratio 10: Rayleigh's formula (exact to < 0.1 % here).
    P1 FEM converges from above; the fine mesh is within 0.6 %."""
    gap = 0.5
    f = np.pi / 6 / (1 + gap) ** 3
    ref = rayleigh_simple_cubic(f, 10.0, 1.0)
    ks = []
    for size in (0.16, 0.08):
        m = build_mesh(
            lattice_cube("sc", 1.0, None, 1, gap_D=gap),
            MeshResolution(far_size_D=size, gas_size_D=None),
        )
        s = ConductionProblem(m).solve(10.0, 1.0, None)
        assert s.flux_imbalance < 1e-6
        ks.append(s.k_W_mK)
    assert ks[1] < ks[0]  # converging from above
    assert ks[1] == pytest.approx(ref, rel=0.006)


def test_dense_sc_array_matches_the_multipole_solution():
    """f = 0.3, k_s/k_g = 10: the exact multipole result (Rayleigh's method, an independent
    code path). The default resolution (within 0.2 %, docs/conduction.md) and one 1.4 times
    coarser, and their h^2 Richardson extrapolation."""
    from particlebed.conduction.mesh import RESOLUTIONS
    from particlebed.conduction.study import plain_conductivity
    from particlebed.physics.lattice_multipole import simple_cubic_multipole
    from particlebed.structure.lattice import lattice_gap_for_fraction

    f = 0.3
    exact = simple_cubic_multipole(f, 10.0, 1.0).k_eff_W_mK
    geom = lattice_cube("sc", 1.0, None, 1, gap_D=lattice_gap_for_fraction("sc", f))
    k = [
        plain_conductivity(geom, 10.0, 1.0, None, RESOLUTIONS["default"].scaled(s))[0]
        .cases[0]
        .k_sg_W_mK
        for s in (1.4, 1.0)
    ]
    assert exact < k[1] < k[0]  # P1 converges from above
    assert k[1] == pytest.approx(exact, rel=0.004)
    extrapolated = (k[1] - (1 / 1.4) ** 2 * k[0]) / (1 - (1 / 1.4) ** 2)
    assert extrapolated == pytest.approx(exact, rel=0.002)


def test_vacuum_sc_with_necks_tends_to_ks_a_over_r():
    """Vacuum SC array with small necks: k = k_s a / R (Batchelor & O'Brien 1977) up to a
    sphere-body correction of order a/R; FEM converges from above as the neck mesh is refined."""
    a = 0.05
    ratios = []
    for rim in (0.25, 0.1):
        m = build_mesh(
            lattice_cube("sc", 1.0, None, 1, neck=a),
            MeshResolution(
                far_size_D=0.2,
                gas_size_D=None,
                neck_factor=0.5,
                rim_factor=rim,
                contacts="resolved",
            ),
        )
        ratios.append(ConductionProblem(m).solve(1.0, 0.0, None).k_W_mK / a)
    assert ratios[1] < ratios[0]
    assert 0.93 < ratios[1] < 1.08


def test_cases_count_the_solid_only_solve_once():
    """One solid-only solve serves every temperature: its CG iterations are charged to the first
    condition only, and each further condition reports its own gas solve's iterations (the same
    sequence of solves repeated by hand on the same mesh)."""
    from particlebed.conduction.study import cube_conductivity
    from particlebed.physics.gas import gas_interface
    from particlebed.physics.solid import silica

    mat = silica()
    geom = lattice_cube("sc", 330e-6, mat, 1)
    coarse = MeshResolution(far_size_D=0.3, gas_size_D=None, cap_film_factor=0.6, cap_size_factor=1)
    mesh = build_mesh(geom, coarse)
    conds = [(300.15, 101325.0), (600.15, 2666.0)]
    # the jump model, whose solves are repeated by hand below
    jump = CubeOptions(gas_model="jump")
    res, _ = cube_conductivity(geom, mat, ConditionGrid(points=conds), jump, mesh=mesh)
    p = ConductionProblem(mesh)
    its = [p.solve(1.0, 0.0, None, key="vacuum").iterations]
    for T, P in conds:
        gi = gas_interface("N2", T + 0.5, P, mat.molar_mass_kg_mol)
        k_s = mat.conductivity(T + 0.5)
        its.append(
            p.solve(
                k_s, gi.state.conductivity_W_mK, gi.kapitza_resistance_m2K_W, key="gas"
            ).iterations
        )
    assert its[0] > 0
    assert [c.iterations for c in res.cases] == [its[0] + its[1], its[2]]


def test_necks_are_set_to_the_jkr_radius():
    """Two overlapping spheres are moved so that their intersection circle has radius a."""
    x = np.array([[0.0, 0.0, 0.0], [0.98, 0.01, 0.0], [2.5, 0.0, 0.0]])
    r = np.full(3, 0.5)
    y, moved, widened = set_necks(x, r, np.array([[0, 1]]), np.array([0.003]), 0.005)
    d = np.linalg.norm(y[1] - y[0])
    assert np.sqrt(0.25 - (d / 2) ** 2) == pytest.approx(0.003, rel=1e-6)
    assert moved < 0.02 and widened == 0


def test_cli_verification_mode(tmp_path, capsys):
    out = tmp_path / "c"
    assert (
        main(
            [
                "conductivity",
                "--structure",
                "sc",
                "-D",
                "1e-3",
                "--cube",
                "1",
                "--volume-fraction",
                str(np.pi / 6 / 1.5**3),
                "--ks",
                "10",
                "--kg",
                "1",
                "--no-kapitza",
                "--resolution",
                "quick",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    d = json.loads(capsys.readouterr().out)
    for key in ("k_sg_W_mK", "k_s_W_mK", "k_g_W_mK", "flux_imbalance", "n_elements", "timings_s"):
        assert key in d
    assert d["flux_imbalance"] < 5e-3
    assert d["k_sg_W_mK"] == pytest.approx(
        rayleigh_simple_cubic(np.pi / 6 / 1.5**3, 10, 1), rel=0.03
    )
    assert (out / "temperature.vtu").stat().st_size > 1000
    assert (out / "midplane.png").stat().st_size > 1000
    import meshio

    mesh = meshio.read(out / "temperature.vtu")
    assert "temperature_K" in mesh.point_data and "heat_flux_W_m2" in mesh.cell_data


def test_cli_bad_input(capsys, tmp_path):
    assert main(["conductivity", "--structure", "sc", "-D", "330e-6", "-P", "-5torr"]) == 2
    assert "pressure" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("not,a,packing\n1,2\n")
    assert main(["conductivity", str(bad)]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert (
        main(["conductivity", "--structure", "sc", "-D", "1e-3", "--volume-fraction", "0.6"]) == 2
    )
    assert "volume_fraction" in capsys.readouterr().err
    assert main(["conductivity"]) == 2
    assert "structure" in capsys.readouterr().err
    from particlebed.io.packing import write_csv
    from particlebed.structure.lattice import lattice_packing
    from particlebed.structure.packing import Packing

    sc = lattice_packing("sc", 1e-3, (6, 6, 6))  # centres on the box faces: move them inside
    box = tuple(b + 1e-3 for b in sc.box_m)
    small = write_csv(Packing(sc.positions_m + 0.5e-3, sc.radii_m, box), tmp_path / "small.csv")
    assert main(["conductivity", str(small), "--cube", "4"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("particlebed conductivity: error: cube") and err.count("\n") == 1


def test_a_failed_gmsh_mesh_is_tried_again_in_a_fixed_order(monkeypatch, capsys):
    """gmsh's HXT now and then gives up on a surface mesh; the cube is built and meshed again
    with the settings of MESH_RETRIES in turn, each said on stderr, and the retry's mesh is
    the one that setting gives on its own."""
    from dataclasses import replace

    from particlebed.conduction import mesh as M

    geom = lattice_cube("sc", 1.0, None, 1, gap_D=0.2)
    res = MeshResolution(far_size_D=0.2, gas_size_D=None)
    calls = []
    generate = M._generate

    def flaky(r, processes, **kw):
        calls.append(r.lc_integration_precision)
        if len(calls) == 1:
            raise Exception("HXT 3D mesh failed")
        generate(r, processes, **kw)

    monkeypatch.setattr(M, "_generate", flaky)
    retried = build_mesh(geom, res)
    assert calls == [res.lc_integration_precision, M.MESH_RETRIES[0]["lc_integration_precision"]]
    assert "meshing again with {'lc_integration_precision': 0.0001}" in capsys.readouterr().err
    monkeypatch.setattr(M, "_generate", generate)
    direct = build_mesh(geom, replace(res, **M.MESH_RETRIES[0]))
    assert retried.n_elements == direct.n_elements
    np.testing.assert_array_equal(retried.tets, direct.tets)

    monkeypatch.setattr(M, "_generate", lambda r, p: (_ for _ in ()).throw(Exception("no")))
    with pytest.raises(M.MeshError, match="could not mesh"):
        build_mesh(geom, res)


def test_cg_that_does_not_converge_is_one_line_not_a_traceback(monkeypatch, capsys):
    """A solve whose CG stops short of its tolerance ends the command with one line naming the
    tolerance (exit 1, as a mesh that fails): it is not the user's input."""
    from particlebed.conduction.linear_solvers import AmgConjugateGradients

    monkeypatch.setattr(AmgConjugateGradients, "max_iterations", 2)  # too few for any cube
    argv = ["conductivity", "--structure", "sc", "-D", "1e-3", "--cube", "1", "--ks", "10"]
    argv += ["--kg", "1", "--no-kapitza", "--resolution", "quick"]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "CG did not reach the relative residual" in err[0], err


def test_free_block_is_scipys_slice_and_follows_a_new_pattern():
    """The cached gather gives A[free][:, free] to the bit, for new values on the same pattern
    and for a new pattern or a new set of free nodes."""
    import scipy.sparse as sp

    from particlebed.conduction.solver import ConductionProblem

    rng = np.random.default_rng(0)
    A = sp.random(600, 600, density=0.02, format="csr", random_state=1)
    A = (A + A.T).tocsr()
    free = rng.random(600) > 0.3
    problem = ConductionProblem.__new__(ConductionProblem)  # only the cache is used
    problem._free_positions = None
    B = sp.random(600, 600, density=0.03, format="csr", random_state=2)
    for M, f in ((A, free), (1.7 * A, free), ((A + B + B.T).tocsr(), free), (A, ~free)):
        got, want = problem._free_block(M, f), M[f][:, f].tocsr()
        for name in ("indptr", "indices", "data"):
            assert np.array_equal(getattr(got, name), getattr(want, name))
    order = rng.permutation(int(free.sum()))  # renumbered: the permuted block
    want = A[free][:, free][order][:, order].toarray()
    assert np.array_equal(problem._free_block(A, free, order).toarray(), want)
    assert np.array_equal(problem._free_block(1.5 * A, free, order).toarray(), 1.5 * want)


def test_negatively_oriented_tetrahedra_are_turned_and_no_others():
    from particlebed.conduction.mesh import _check_orientation

    mesh = build_layered_mesh(1.0, 0.5, 0.25)
    pts, good = mesh.points, mesh.tets.copy()

    def volumes(tets):
        a, b, c, d = (pts[:, tets[k]] for k in range(4))
        return np.einsum("ij,ij->j", np.cross(b - a, c - a, axis=0), d - a)

    assert (volumes(good) > 0).all()
    flip = np.arange(good.shape[1]) % 3 == 0
    tets = good.copy()
    tets[1, flip], tets[3, flip] = good[3, flip], good[1, flip]  # negative, another pair swapped
    _check_orientation(pts, tets)
    assert (volumes(tets) > 0).all()
    np.testing.assert_array_equal(tets[:, ~flip], good[:, ~flip])
    # a turned tetrahedron has its own four nodes
    np.testing.assert_array_equal(np.sort(tets[:, flip], axis=0), np.sort(good[:, flip], axis=0))
