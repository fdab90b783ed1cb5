"""Subgrid contacts (conduction/subgrid.py): the inner problem against closed forms, and the
cube with caps against k_s a/R (vacuum) and against the resolved necks (docs/conduction.md)."""

import numpy as np
import pytest

from particlebed.conduction.geometry import lattice_cube
from particlebed.conduction.mesh import MeshResolution, build_mesh
from particlebed.conduction.solver import ConductionProblem, cap_couplings
from particlebed.conduction.subgrid import ContactPair, InnerProblem


def test_inner_problem_in_vacuum_is_the_constriction_less_the_cap_spreading():
    """k_g = 0 and a << b: per side, 1/(4 k_s a) (the neck's constriction) = 1/(H pi b^2)
    (the coupling of the flat cap, nearly uniform flux) + 8/(3 pi^2 k_s b) (the
    mean-temperature spreading resistance of a uniform-flux disk on a half-space), and the
    mesh's cap lies t = h(b)/2 above the midplane: 1/(2 h) = 1/H + t/k_s. The inner FEM is
    second order."""
    a, b, k_s = 0.0015, 0.125, 1.7
    pair = ContactPair(0.5, 0.5, a, b)
    H = 1.0 / (np.pi * b**2 * (1 / (4 * k_s * a) - 8 / (3 * np.pi**2 * k_s * b)))
    t = 0.5 * float(pair.film_width(np.array([b]))[0])
    exact = 1.0 / (2 * (1 / H + t / k_s))
    h = [InnerProblem(pair, resolution=s).cap_conductance(k_s) for s in (1, 2)]
    assert h[0] == pytest.approx(exact, rel=0.01)
    assert (4 * h[1] - h[0]) / 3 == pytest.approx(exact, rel=2e-3)


def test_inner_problem_small_cap_is_the_film_in_parallel():
    """A gap (no neck) and a cap small enough that the solid's spreading inside it does not
    matter (H b << k_s): h pi b^2 is the film integrated over the cap,
    int 2 pi r k_g/(h + 2g) dr."""
    pair = ContactPair(0.5, 0.5, 0.0, 0.01, gap_D=0.01)
    k_s, k_g, g = 100.0, 1.0, 0.002
    r = np.linspace(0, pair.cap_radius_D, 20001)
    f = 2 * np.pi * r * k_g / (pair.film_width(r) + 2 * g)
    film = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(r)))
    h = InnerProblem(pair).cap_conductance(k_s, k_g, g)
    assert h * np.pi * pair.cap_radius_D**2 == pytest.approx(film, rel=0.01)


def test_inner_problem_tends_to_vacuum_as_the_gas_vanishes():
    p = InnerProblem(ContactPair(0.5, 0.5, 0.0015, 0.125))
    vac = p.cap_conductance(1.4)
    assert p.cap_conductance(1.4, 1e-9, 1e-4) == pytest.approx(vac, rel=1e-5)
    # gas adds conductance, and more of it at a smaller jump distance (higher pressure)
    assert vac < p.cap_conductance(1.4, 0.026, 0.02) < p.cap_conductance(1.4, 0.026, 5e-4)


def test_gap_classes_interpolate_the_cap_conductance():
    """A gap's h is interpolated linearly in log width between classes 1.5 apart: within
    0.3 % of its own inner problem halfway between them (perfect interfaces, k_s/k_g = 100,
    and silica/N2 at 760 Torr)."""
    for k_s, k_g, g in ((100.0, 1.0, 0.0), (1.4, 0.026, 5e-4)):
        h = [
            InnerProblem(ContactPair(0.5, 0.5, 0.0, 0.125, gap_D=w)).cap_conductance(k_s, k_g, g)
            for w in (0.01, 0.01 * 1.5**0.5, 0.015)
        ]
        assert 0.5 * (h[0] + h[2]) == pytest.approx(h[1], rel=3e-3)


@pytest.fixture(scope="module")
def sc_subgrid_mesh():
    """One SC cell with necks a/R = 0.05 as subgrid contacts (quarter caps on the 12 edges)."""
    geom = lattice_cube("sc", 1.0, None, 1, neck=0.05)
    return geom, build_mesh(
        geom, MeshResolution(far_size_D=0.16, gas_size_D=None, contacts="subgrid")
    )


def test_sc_cell_caps_and_links(sc_subgrid_mesh):
    _, m = sc_subgrid_mesh
    assert m.n_links == 12  # one per cube edge
    assert np.unique(m.cap_of_triangle).size == 24
    assert len(m.contact_classes) == 1
    # quarter caps: the triangles of each cover a quarter of pi b^2
    b = m.contact_classes[0].cap_radius_D
    P, T = m.points, m.cap_triangles
    area = 0.5 * np.linalg.norm(
        np.cross(P[:, T[1]] - P[:, T[0]], P[:, T[2]] - P[:, T[0]], axis=0), axis=0
    )
    per_cap = np.bincount(m.cap_of_triangle, weights=area)
    np.testing.assert_allclose(per_cap, np.pi * b**2 / 4, rtol=0.02)
    # the neck's share in the cube equals the caps' share on the lattice's mirror faces
    np.testing.assert_allclose(m.link_neck_weight, 1.0, rtol=0.03)
    # the coupling of two opposite caps conserves heat: its rows sum to zero
    C = cap_couplings(m)[0]
    assert np.abs(np.asarray(C.sum(axis=1))).max() < 1e-12 * np.abs(C).max()


def test_vacuum_sc_subgrid_tends_to_ks_a_over_r(sc_subgrid_mesh):
    """Vacuum SC array, subgrid necks: k = k_s a / R (Batchelor & O'Brien) within the
    sphere-body correction O(a/R), without meshing the neck (resolved needs a/100 at the rim
    for 2 %, test_conduction)."""
    _, m = sc_subgrid_mesh
    s = ConductionProblem(m).solve(1.0, 0.0, None)
    assert s.k_W_mK / 0.05 == pytest.approx(1.0, abs=0.05)
    assert s.flux_imbalance < 1e-3


def test_subgrid_mesh_survives_the_mesh_cache(sc_subgrid_mesh, tmp_path):
    from particlebed.conduction.mesh_store import load_mesh, save_mesh

    _, m = sc_subgrid_mesh
    save_mesh(m, tmp_path / "m.npz", "k")
    back = load_mesh(tmp_path / "m.npz", "k")
    assert back.contact_classes == m.contact_classes
    a = ConductionProblem(m).solve(1.0, 0.1, None).k_W_mK
    assert ConductionProblem(back).solve(1.0, 0.1, None).k_W_mK == a


def test_unknown_contact_models_are_refused_before_meshing():
    from particlebed.conduction import LatticeSpec, conductivity
    from particlebed.errors import ParameterError
    from particlebed.study import StudyConfig

    with pytest.raises(ParameterError):
        conductivity(LatticeSpec("sc", 330e-6, cells=1), contacts="bridges")
    assert StudyConfig().contacts == "subgrid"
    assert StudyConfig(contacts="resolved").contacts == "resolved"
    with pytest.raises(ParameterError):
        StudyConfig(contacts="caps")


@pytest.mark.slow
def test_contacts_option_reaches_the_result():
    """conductivity(contacts=...) picks the contact model (about a minute: a resolved mesh)."""
    from particlebed.conduction import LatticeSpec, conductivity

    spec = LatticeSpec("sc", 330e-6, cells=1)
    sub = conductivity(spec, resolution="quick")
    assert sub.contacts == "subgrid" and sub.n_subgrid_links == 12
    res = conductivity(spec, resolution="quick", contacts="resolved")
    assert res.contacts == "resolved" and res.n_subgrid_links == 0
    assert res.to_dict()["contacts"] == "resolved"
    assert res.cases[0].k_sg_W_mK == pytest.approx(sub.cases[0].k_sg_W_mK, rel=0.1)


def test_neck_share_of_a_cap_cut_by_a_cube_face():
    """A neck inside the cube keeps its whole constriction even where a face cuts its caps;
    on a face it is half inside, on an edge a quarter, outside none."""
    from particlebed.conduction.mesh_caps import _disk_fraction

    u = np.array([1.0, 0.0, 0.0])
    assert _disk_fraction(np.array([0.5, 0.5, 0.5]), u, 0.01, 1.0) == 1.0
    assert _disk_fraction(np.array([0.5, 0.0, 0.5]), u, 0.01, 1.0) == pytest.approx(0.5, abs=0.02)
    assert _disk_fraction(np.array([0.5, 0.0, 0.0]), u, 0.01, 1.0) == pytest.approx(0.25, abs=0.02)
    assert _disk_fraction(np.array([0.5, -0.02, 0.5]), u, 0.01, 1.0) == 0.0
    assert _disk_fraction(np.array([0.5, 0.5, 0.5]), u, 0.0, 1.0) == 0.0  # a gap


def test_solid_coarse_space_keeps_the_solution_and_cuts_iterations(sc_subgrid_mesh):
    """The coarse space of one constant per solid piece (the spheres, joined only by their
    caps' couplings) changes CG's path, not the answer: the same k to 1e-9 with and without,
    in vacuum and with gas, and no more iterations."""
    from particlebed.conduction.linear_solvers import AmgConjugateGradients
    from particlebed.conduction.solver import solid_pieces

    _, m = sc_subgrid_mesh
    assert np.unique(solid_pieces(m)[solid_pieces(m) >= 0]).size == 8  # the cell's 8 eighths
    out = {}
    for space in ("none", "solids"):
        p = ConductionProblem(m, solver=AmgConjugateGradients(coarse_space=space))
        out[space] = [p.solve(1.0, 0.0, None, rtol=1e-11), p.solve(1.4, 0.026, 1e-4, rtol=1e-11)]
    for a, b in zip(out["none"], out["solids"], strict=True):
        assert b.k_W_mK == pytest.approx(a.k_W_mK, rel=1e-9)
        assert b.iterations <= a.iterations


def test_balancing_preconditioner_is_symmetric_and_exact_on_the_coarse_space():
    """(I - QA) M (I - AQ) + Q with Q = Z (Z^T A Z)^-1 Z^T: symmetric for a symmetric M, and
    it inverts A on the span of Z exactly (P A Z y = Z y), whatever M is."""
    import scipy.sparse as sp

    from particlebed.conduction.linear_solvers import _balanced

    rng = np.random.default_rng(3)
    n = 60
    B = sp.random(n, n, density=0.1, random_state=4)
    A = (B @ B.T + sp.eye(n)).tocsr()
    label = rng.integers(-1, 5, n)
    keep = label >= 0
    Z = sp.csr_matrix((np.ones(keep.sum()), (np.nonzero(keep)[0], label[keep])), shape=(n, 5))
    Mdense = np.diag(rng.uniform(0.5, 2.0, n))
    P = _balanced(A, sp.csr_matrix(Mdense), Z)
    x, y = rng.normal(size=n), rng.normal(size=n)
    assert x @ (P @ y) == pytest.approx(y @ (P @ x), rel=1e-12)
    c = rng.normal(size=5)
    np.testing.assert_allclose(P @ (A @ (Z @ c)), Z @ c, rtol=1e-10, atol=1e-12)


def _subgrid_volumes(geom, glue: bool) -> tuple[list[int], np.ndarray]:
    """Entities per dimension and the sorted volumes of the subgrid model of ``geom``."""
    import gmsh

    from particlebed.conduction import mesh as M
    from particlebed.conduction import mesh_caps

    M._init_gmsh(False, 1)
    gmsh.model.add("glue")
    try:
        mesh_caps._subgrid_model(geom, M._contact_caps(geom, MeshResolution()), glue=glue)
        counts = [len(gmsh.model.getEntities(d)) for d in range(4)]
        vols = np.sort([gmsh.model.occ.getMass(3, t) for _, t in gmsh.model.getEntities(3)])
    finally:
        gmsh.model.remove()
    return counts, vols


def test_glued_booleans_give_the_general_ones_shapes():
    """The glue option (mesh._subgrid_model) is only valid for shapes that meet in coinciding
    faces; on an FCC cell (12 caps per sphere, caps cut by the cube's faces) it gives the same
    entities and volumes as OpenCASCADE's general booleans."""
    geom = lattice_cube("fcc", 1.0, None, 1, neck=0.02)
    glued, general = _subgrid_volumes(geom, True), _subgrid_volumes(geom, False)
    assert glued[0] == general[0]
    np.testing.assert_allclose(glued[1], general[1], rtol=1e-9)


def test_a_failed_glue_check_meshes_without_glue(monkeypatch, capsys):
    """If a glued boolean fails its volume check, the geometry is built again without glue."""
    import gmsh

    from particlebed.conduction import mesh as M
    from particlebed.conduction import mesh_caps

    geom = lattice_cube("sc", 1.0, None, 1, neck=0.05)
    res = MeshResolution(far_size_D=0.3, gas_size_D=None, cap_film_factor=0.6)
    normal = build_mesh(geom, res)

    def fail(*_):
        raise mesh_caps._GlueFailed("test")

    monkeypatch.setattr(mesh_caps, "_check_capped", fail)
    again = build_mesh(geom, res)
    assert "again without glue" in capsys.readouterr().err
    assert again.n_elements == pytest.approx(normal.n_elements, rel=0.01)
    assert again.n_links == normal.n_links
    # and the check itself: a sphere that the glue left whole is not a capped sphere
    monkeypatch.undo()
    M._init_gmsh(False, 1)
    gmsh.model.add("whole")
    try:
        sph = gmsh.model.occ.addSphere(0, 0, 0, 0.5)
        gmsh.model.occ.synchronize()
        with pytest.raises(mesh_caps._GlueFailed):
            mesh_caps._check_capped([(3, sph)], 0.5, [0.15])
    finally:
        gmsh.model.remove()
