"""Edge flips to a Delaunay surface mesh (conduction/surface_delaunay.py), against qhull's
Delaunay triangulation of a plane and convex hull of points on a sphere."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay

from particlebed.conduction.surface_delaunay import delaunay_flips


def _as_set(triangles: np.ndarray) -> set[tuple[int, ...]]:
    return {tuple(sorted(t)) for t in np.asarray(triangles).tolist()}


def _grid(n: int = 25, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Jittered grid points of the plane z = 0, each square split along the same diagonal."""
    rng = np.random.default_rng(seed)
    ij = np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="ij"), -1).reshape(-1, 2)
    xy = ij + rng.uniform(-0.3, 0.3, ij.shape) * ((ij > 0) & (ij < n - 1))
    idx = np.arange(n * n).reshape(n, n)
    tris = []
    for i in range(n - 1):
        for j in range(n - 1):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            tris += [(a, b, c), (a, c, d)]
    return np.c_[xy, np.zeros(len(xy))], np.array(tris)


def _normals(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    p = points[tri]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def test_plane_becomes_qhulls_delaunay_triangulation():
    points, tri = _grid()
    new, flips = delaunay_flips(points, tri, np.zeros(len(tri), int), np.zeros((0, 2), int))
    assert flips > 100
    assert _as_set(new) == _as_set(Delaunay(points[:, :2]).simplices)
    assert new.shape == tri.shape
    assert np.all(_normals(points, new)[:, 2] > 0)  # every triangle keeps its orientation


def _scrambled_sphere(n: int, flips: int, seed: int):
    """Points on the unit sphere, their convex hull (outward), and the hull with ``flips``
    random edges flipped (each flip keeps the orientation and makes no duplicate edge)."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    hull = ConvexHull(v).simplices
    inward = (_normals(v, hull) * v[hull].mean(axis=1)).sum(axis=1) < 0
    hull = np.where(inward[:, None], hull[:, [0, 2, 1]], hull)
    tri = hull.copy()
    done = 0
    while done < flips:
        t1 = rng.integers(len(tri))
        k1 = rng.integers(3)
        a, b, c = tri[t1, k1], tri[t1, (k1 + 1) % 3], tri[t1, (k1 + 2) % 3]
        (t2,) = [t for t in np.nonzero((tri == a).any(1) & (tri == b).any(1))[0] if t != t1]
        d = [x for x in tri[t2] if x not in (a, b)][0]
        if any({c, d} <= set(t) for t in tri.tolist()):
            continue
        new1, new2 = (a, d, c), (d, b, c)
        mean = _normals(v, tri[[t1]])[0] + _normals(v, tri[[t2]])[0]
        if min(_normals(v, np.array([new1, new2])) @ mean) <= 0:
            continue
        tri[t1], tri[t2] = new1, new2
        done += 1
    return v, hull, tri


def test_scrambled_sphere_mesh_flips_back_to_the_convex_hull():
    v, hull, tri = _scrambled_sphere(400, 60, seed=1)
    assert _as_set(tri) != _as_set(hull)
    new, flips = delaunay_flips(v, tri, np.zeros(len(tri), int), np.zeros((0, 2), int))
    assert flips > 0  # (two random flips may undo each other)
    assert _as_set(new) == _as_set(hull)
    assert np.all((_normals(v, new) * v[new].mean(axis=1)).sum(axis=1) > 0)
    # a Delaunay mesh is left as it is
    again, none = delaunay_flips(v, hull, np.zeros(len(hull), int), np.zeros((0, 2), int))
    assert none == 0 and np.array_equal(again, hull)


def test_fixed_edges_and_surface_borders_stay():
    points, tri = _grid(12, seed=3)
    # every diagonal fixed: nothing can flip
    diagonals = tri[0::2][:, [0, 2]]
    same, flips = delaunay_flips(points, tri, np.zeros(len(tri), int), diagonals)
    assert flips == 0 and np.array_equal(same, tri)
    # two surfaces side by side: no triangle crosses from one to the other, whose areas stay
    x = points[tri][:, :, 0].mean(axis=1)
    surface = np.where(x < 5.5, 7, 11)
    new, flips = delaunay_flips(points, tri, surface, np.zeros((0, 2), int))
    assert flips > 0
    for s in (7, 11):
        before = np.abs(_normals(points, tri[surface == s])[:, 2]).sum()
        after = np.abs(_normals(points, new[surface == s])[:, 2]).sum()
        assert after == pytest.approx(before, rel=1e-12)


def test_bad_triangles_are_refused():
    points, tri = _grid(4)
    with pytest.raises(ValueError, match="does not exist"):
        delaunay_flips(points, tri + len(points), np.zeros(len(tri), int), np.zeros((0, 2)))
    with pytest.raises(ValueError, match="one surface per triangle"):
        delaunay_flips(points, tri, np.zeros(3, int), np.zeros((0, 2)))
    three = np.vstack([tri, tri[:1]])  # an edge of three triangles of one surface
    with pytest.raises(ValueError, match="more than two triangles"):
        delaunay_flips(points, three, np.zeros(len(three), int), np.zeros((0, 2)))


def test_unsmoothed_flipped_surfaces_give_the_smoothed_meshs_k():
    """The defaults (gmsh's surfaces unsmoothed, then flipped to Delaunay) against gmsh's
    smoothed surfaces, on an SC cell with JKR necks: the flips never lower the solid-gas
    triangles' least quality, which stays well away from flat, and the solid's k changes by
    far less than the verification's margins (a 5e-6 relative change here)."""
    from dataclasses import replace

    from particlebed.conduction.geometry import lattice_cube
    from particlebed.conduction.mesh import MeshResolution, build_mesh
    from particlebed.conduction.solver import ConductionProblem
    from particlebed.physics.solid import silica

    geom = lattice_cube("sc", 330e-6, silica(), 1)
    res = MeshResolution(far_size_D=0.3, gas_size_D=None, cap_film_factor=0.6, cap_size_factor=1)
    assert res.surface_smoothing == 0 and res.delaunay_surfaces

    def least_quality(mesh) -> float:
        p = mesh.points.T[mesh.interface.T]
        e = np.linalg.norm(p - p[:, [1, 2, 0]], axis=2)
        area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
        return float(np.min(16 * area**2 / (e.sum(axis=1) * e.prod(axis=1))))  # 2 r / R

    default = build_mesh(geom, res)
    unflipped = build_mesh(geom, replace(res, delaunay_surfaces=False))
    smoothed = build_mesh(geom, replace(res, surface_smoothing=1, delaunay_surfaces=False))
    assert least_quality(default) >= least_quality(unflipped)
    assert least_quality(default) > 0.3
    k = [
        ConductionProblem(m).solve(1.0, 0.0, None, key="vacuum").k_W_mK for m in (default, smoothed)
    ]
    assert k[0] == pytest.approx(k[1], rel=1e-4)


def test_a_surface_mesh_that_cannot_be_flipped_is_left_as_gmsh_made_it(monkeypatch, capsys):
    """An error of the flips (a surface mesh that is not a manifold) leaves the surfaces as
    they are, says so, and the cube is still meshed."""
    from particlebed.conduction import surface_delaunay
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.conduction.mesh import MeshResolution, build_mesh

    def refuse(*_args, **_kwargs):
        raise ValueError("an edge is shared by more than two triangles of one surface")

    monkeypatch.setattr(surface_delaunay, "delaunay_flips", refuse)
    geom = lattice_cube("sc", 1.0, None, 1, gap_D=0.2)
    mesh = build_mesh(geom, MeshResolution(far_size_D=0.3, gas_size_D=None))
    assert mesh.n_elements > 0
    assert "not flipped to Delaunay" in capsys.readouterr().err


@pytest.mark.parametrize("smoothing", [-1, 0.5, float("nan"), "1", True])
def test_bad_surface_smoothing_is_refused_before_any_meshing(smoothing):
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.conduction.mesh import MeshResolution, build_mesh
    from particlebed.errors import ParameterError

    geom = lattice_cube("sc", 1.0, None, 1, gap_D=0.2)
    with pytest.raises(ParameterError, match="surface_smoothing.*whole number >= 0"):
        build_mesh(geom, MeshResolution(surface_smoothing=smoothing))
