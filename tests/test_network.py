"""The thermal network of a whole bed (particlebed.network), against references outside it.

References: Holm's constriction 2 k_s a and Batchelor & O'Brien's (1977) vacuum lattice
k = k_s a / R; series resistances of a chain; the symmetry of the simple-cubic lattice;
Kirchhoff's flux balance; the closed form of the parallel-gap film integral and its
pi k_g R ln(R / delta) asymptotics (physics.md section 5); the growth of the near-contact
conductance like pi k_g R ln(alpha^2) (Batchelor & O'Brien); the sphere's Neumann function
(harmonic, uniform normal flux) and the double average of ln|x - x'| over an isothermal disk,
both by direct numerical evaluation.
"""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad

from particlebed.errors import ParameterError
from particlebed.network import network_conductivity, pair_geometry
from particlebed.network.api import _regions, _solve_direction
from particlebed.network.conductances import (
    DISK_LOG_MEAN,
    PairGeometry,
    body_resistance,
    film_integral,
    outer_film,
    pair_conductances,
)
from particlebed.network.inner import inner_eta, regularised_conductance, solve_inner
from particlebed.network.solver import solve_plates
from particlebed.physics.solid import load_material
from particlebed.structure.lattice import lattice_packing
from particlebed.structure.packing import Packing

SILICA = load_material("silica")
D = 330e-6
R = D / 2


def _sc(n=6, d=D):
    return lattice_packing("sc", d, (n, n, n))


def _a_R():
    g = pair_geometry(_sc(2), SILICA)
    return float(g.neck_radius_m[g.contact].mean()) / R


# ---------------------------------------------------------------- vacuum: necks and bodies


def test_sc_lattice_in_vacuum_is_ks_a_over_r():
    """Batchelor & O'Brien (1977): an SC array of spheres touching on necks of radius a << R
    conducts k = k_s a / R in vacuum (pair conductance 2 k_s a); the sphere's finite size
    lowers it by the body resistance, (a / pi R)(ln(R/a) + 1/2) relative: 0.6 % here."""
    r = network_conductivity(_sc(6), SILICA, "N2", 300.15, 101325.0, directions="xyz")
    a_r = _a_R()
    ks = SILICA.conductivity(300.65)
    for c in r.cases:
        ratio = c.k_s_W_mK / (ks * a_r)
        assert ratio == pytest.approx(1.0, abs=0.01)
        assert ratio == pytest.approx(1.0 / (1.0 + a_r / np.pi * (np.log(1 / a_r) + 0.5)), 1e-9)


def test_a_chain_of_spheres_is_its_conductances_in_series():
    """Kirchhoff: a chain of touching spheres of mixed radii between two plates conducts
    1 / sum(1 / H_pair), with each pair's H from its own radii."""
    rad = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2]) * R
    z = np.concatenate([[0.0], np.cumsum(rad[:-1] + rad[1:])]) + rad[0]
    x = np.column_stack([np.full(6, 2 * R), np.full(6, 2 * R), z])
    pk = Packing(x, rad, (4 * R, 4 * R, z[-1] + 2 * R))
    geom = pair_geometry(pk, SILICA)
    assert geom.contact.sum() == 5
    for kg, g in ((0.0, 0.0), (0.026, 1.5e-7)):
        h = pair_conductances(geom, 1.37, kg, g).total_W_K
        sol = solve_plates(6, geom.i, geom.j, h, np.array([0]), np.array([5]), "direct")
        assert sol.heat_in_W_K == pytest.approx(1.0 / np.sum(1.0 / h[geom.contact]), 1e-12)


def test_body_resistance_of_a_sphere_between_two_small_contacts():
    """The pair resistance of a chain in vacuum, 1/(2 k_s a) + (ln(R/a) + 1/2) / (2 pi k_s R),
    from the sphere's Neumann function; here its two inputs are checked directly: the Neumann
    function (1/4pi)[2/|x-y| + (1/R) ln(2R/(R - x.y/R + |x-y|))] is harmonic inside and has a
    uniform normal derivative -1/R^2 on the surface away from y, and two draws from an
    isothermal disk's flux (density 1/(2 pi a sqrt(a^2 - r^2))) have <ln|x - x'|> =
    ln a + ln 4 - 3/2 (Monte Carlo)."""
    y = np.array([0.0, 0.0, 1.0])

    def u(p):
        w = np.linalg.norm(p - y, axis=-1)
        return 2 / w + np.log(2 / (1 - p @ y + w))

    rng = np.random.default_rng(3)
    for _ in range(5):
        v = rng.normal(size=3)
        v /= np.linalg.norm(v)
        if v[2] > 0.9:
            continue
        h = 1e-5
        assert (u((1 + h) * v) - u((1 - h) * v)) / (2 * h) == pytest.approx(-1.0, 1e-6)
    p = np.array([0.2, -0.3, 0.1])
    h = 1e-3
    lap = sum((u(p + h * e) + u(p - h * e) - 2 * u(p)) / h**2 for e in np.eye(3))
    assert abs(lap) < 1e-4
    n = 1_000_000

    def draw():
        q = rng.random(n)
        rho = np.sqrt(1 - (1 - q) ** 2)
        ph = rng.random(n) * 2 * np.pi
        return rho * np.cos(ph), rho * np.sin(ph)

    (x1, y1), (x2, y2) = draw(), draw()
    mean = np.mean(0.5 * np.log((x1 - x2) ** 2 + (y1 - y2) ** 2))
    assert mean == pytest.approx(DISK_LOG_MEAN, abs=2e-3)
    # and the body resistance with r_e = a is that correction
    a = 0.003 * R
    s = body_resistance(1.0, R, a)
    assert s == pytest.approx((np.log(R / a) + 0.5) / (4 * np.pi * R), 1e-12)


# ---------------------------------------------------------------- symmetry and balance


def test_sc_lattice_is_isotropic_and_conserves_heat():
    """k_x = k_y = k_z for the simple-cubic lattice, with gas; heat in = heat out (direct and
    AMG-CG); whole-bed and bulk k agree in the lattice."""
    r = network_conductivity(
        _sc(6), SILICA, "N2", (300.15, 973.15), (2666.4, 101325.0), directions="xyz"
    )
    assert r.flux_imbalance < 1e-8
    for T in (300.15, 973.15):
        for P in (2666.4, 101325.0):
            ks = [c.k_sg_W_mK for c in r.cases if c.temperature_K == T and c.pressure_Pa == P]
            assert len(ks) == 3
            assert max(ks) - min(ks) < 1e-8 * max(ks)
            bulk = [
                c.k_sg_bulk_W_mK for c in r.cases if c.temperature_K == T and c.pressure_Pa == P
            ]
            assert bulk[0] == pytest.approx(ks[0], rel=0.02)  # the bulk estimator, ~1 % here
    pk = _sc(5)
    geom = pair_geometry(pk, SILICA)
    h = pair_conductances(geom, 1.37, 0.026, 1.5e-7).total_W_K
    regions = _regions(pk, 0.5, 2.0)
    direct = _solve_direction(pk, geom, h, regions, 2, "direct")["plate"]
    amg = _solve_direction(pk, geom, h, regions, 2, "amg")["plate"]
    assert direct.flux_imbalance < 1e-10 and amg.flux_imbalance < 1e-8
    assert amg.heat_in_W_K == pytest.approx(direct.heat_in_W_K, 1e-8)


def test_a_random_packing_conserves_heat_and_its_directions_differ_little():
    """A random loose packing (spheres dropped on a grid with jitter, not touching): gas
    only; the flux balances and k_x, k_y, k_z are of one size."""
    rng = np.random.default_rng(5)
    g = np.stack(np.meshgrid(*[np.arange(7)] * 3, indexing="ij"), -1).reshape(-1, 3)
    x = (g + 0.5) * 1.08 * D + rng.uniform(-0.03, 0.03, g.shape) * D
    pk = Packing(x, np.full(len(x), R), (7.56 * D, 7.56 * D, 7.56 * D))
    r = network_conductivity(pk, SILICA, "N2", 300.15, 101325.0, directions="xyz")
    assert r.n_contacts == 0
    assert r.flux_imbalance < 1e-8
    k = [c.k_sg_W_mK for c in r.cases]
    assert max(k) / min(k) < 1.1
    assert all(c.k_s_W_mK == 0 for c in r.cases)


def test_amg_with_the_set_up_hierarchy_gives_the_direct_solution():
    """solver="amg": the hierarchy built in the set-up from the first condition's
    conductances preconditions the conditions (rebuilt where CG's iterations triple), and k
    agrees with the direct solve to the CG tolerance."""
    pk = _sc(5)
    conds = ((300.15, 973.15), (2666.4, 101325.0))
    amg = network_conductivity(pk, SILICA, "N2", *conds, directions="xz", solver="amg")
    direct = network_conductivity(pk, SILICA, "N2", *conds, directions="xz", solver="direct")
    assert amg.timings_s["hierarchy_s"] > 0 and len(amg.timings_s["conditions_s"]) == 4
    for a, d in zip(amg.cases, direct.cases, strict=True):
        assert a.solver == "amg" and d.solver == "direct"
        assert a.k_sg_W_mK == pytest.approx(d.k_sg_W_mK, rel=1e-8)
        assert 0 < a.iterations < 30


# ---------------------------------------------------------------- sphere and wall


def test_sphere_wall_conductance_against_closed_forms():
    """A sphere on an isothermal plane (conductances.wall_conductances, the mirror-image pair):
    in vacuum the neck 4 k_s a (Holm, one half-space) in series with the body,
    1 / (1 / (4 k_s a) + (ln(R / a) + 1/2) / (4 pi k_s R)), with the zero-load JKR neck of a
    sphere on a plane (R* = R: 2^(2/3) times a sphere pair's); with gas (jump model, no
    matrix term) at a gap delta the radial tubes from the sphere to its face on the plane
    (quad over the face, the square of the lone sphere's box, whose circles' angles are
    closed-form: k_g / (Lambda + 2 g J) per area, Lambda = rho^2 (rho - R) / (s R),
    J = rho^3 / (s R^2), s = R + delta: the image pair's jump 2 g puts one at the wall too),
    approached as k_s / k_g grows (the solid's spreading and body resistance vanish like
    k_g / k_s)."""
    from particlebed.network.api import wall_pairs
    from particlebed.network.conductances import wall_conductances
    from particlebed.physics.contact import effective_modulus, jkr_contact_radius

    e_star = effective_modulus(SILICA.youngs_modulus_Pa, SILICA.poisson_ratio)
    ks = 1.4
    touching = Packing(np.array([[0.0, 0.0, R]]), np.array([R]), (D, D, D))
    w = wall_pairs(touching, SILICA, 2, 0.0)
    assert w.sphere.tolist() == [0] and bool(w.image.contact[0])
    a = jkr_contact_radius(R, e_star, SILICA.work_of_adhesion_J_m2)
    assert w.image.neck_radius_m[0] == pytest.approx(a, rel=1e-12)
    assert a / jkr_contact_radius(R / 2, e_star, SILICA.work_of_adhesion_J_m2) == pytest.approx(
        2 ** (2 / 3), rel=1e-12
    )
    vacuum = wall_conductances(w.image, ks, 0.0, 0.0)[0]
    closed = 1.0 / (1.0 / (4 * ks * a) + (np.log(R / a) + 0.5) / (4 * np.pi * ks * R))
    assert vacuum == pytest.approx(closed, rel=1e-12)
    for delta_R in (0.02, 0.1, 0.2):
        lone = Packing(np.array([[0.0, 0.0, R * (1 + delta_R)]]), np.array([R]), (D, D, 2 * D))
        w = wall_pairs(lone, SILICA, 2, 0.0)
        assert not w.image.contact[0] and w.image.cutoff_radius_m[0] == pytest.approx(R)
        # the face on the wall: the square of the lone sphere's box, |x|, |y| <= R
        assert w.image.face_area_m2[0] == pytest.approx(4 * R**2, rel=1e-12)
        s_w = R * (1 + delta_R)
        for g in (0.0, 1e-6):
            deviation = []
            for alpha in (1e3, 1e4):
                kg = ks / alpha

                def ring(r, kg=kg, g=g, s_w=s_w):
                    # the circle's angle inside the square |x|, |y| <= R, times r
                    theta = 2 * np.pi - (8 * np.arccos(R / r) if r > R else 0.0)
                    rho = np.hypot(r, s_w)
                    per_area = kg / (rho**2 * (rho - R) / (s_w * R) + 2 * g * rho**3 / (s_w * R**2))
                    return theta * r * per_area

                film = quad(ring, 0, R, limit=400)[0] + quad(ring, R, np.sqrt(2) * R, limit=200)[0]
                h = wall_conductances(w.image, ks, kg, g, matrix_coefficient=0.0, gas_model="jump")
                deviation.append(h[0] / film - 1.0)
            assert -0.012 < deviation[0] < deviation[1] < 0.0
            assert deviation[1] > -0.0012


def test_sc_columns_between_walls_are_their_contacts_in_series():
    """SC block between two isothermal walls (boundary="walls"): in vacuum each column is its
    two sphere-wall contacts and n - 1 sphere pairs in series (the closed forms of the
    contacts), k = n^2 columns x (n D) / ((n D)^2 R_column); heat in = heat out; with gas at
    760 Torr within 1 % of the infinite lattice's H / d, as the walls lie on its mirror planes
    (their own jump and neck are the difference)."""
    from particlebed.physics.contact import effective_modulus, jkr_contact_radius

    n = 5
    pk = _sc(n - 1)
    assert pk.n_particles == n**3
    r = network_conductivity(pk, SILICA, "N2", 300.15, 101325.0, directions="xz", boundary="walls")
    assert r.boundary == "walls" and r.flux_imbalance < 1e-10
    ks = SILICA.conductivity(300.65)
    e_star = effective_modulus(SILICA.youngs_modulus_Pa, SILICA.poisson_ratio)
    a_w = jkr_contact_radius(R, e_star, SILICA.work_of_adhesion_J_m2)
    a_p = jkr_contact_radius(R / 2, e_star, SILICA.work_of_adhesion_J_m2)
    r_wall = 1 / (4 * ks * a_w) + (np.log(R / a_w) + 0.5) / (4 * np.pi * ks * R)
    r_pair = 1 / (2 * ks * a_p) + 2 * (np.log(R / a_p) + 0.5) / (4 * np.pi * ks * R)
    k_s = n * n / (2 * r_wall + (n - 1) * r_pair) * (n * D) / (n * D) ** 2
    for c in r.cases:
        assert c.k_s_W_mK == pytest.approx(k_s, rel=1e-10)
    from particlebed.physics.gas import gas_interface

    block = _sc(4)
    geom = pair_geometry(block, SILICA)
    mid = block.positions_m[geom.i] + 0.5 * geom.offset_m
    p = int(np.argmin(np.linalg.norm(mid - block.positions_m.mean(axis=0), axis=1)))
    assert geom.face_area_m2[p] == pytest.approx(D**2, rel=1e-6)
    gi = gas_interface("N2", 300.65, 101325.0, SILICA.molar_mass_kg_mol)
    h = pair_conductances(geom, ks, gi.state.conductivity_W_mK, gi.jump_distance_m).total_W_K
    infinite = float(h[p] / D)
    assert r.cases[0].k_sg_W_mK == pytest.approx(infinite, rel=0.01)
    with pytest.raises(ParameterError):
        network_conductivity(pk, SILICA, "N2", 300.15, 101325.0, boundary="plates")


def _power_diagram_faces(x: np.ndarray, r: np.ndarray) -> dict:
    """{(i, j): area} of the closed faces of the power (radical Voronoi) diagram, from qhull
    alone: the lower hull of the lifted points (x, |x|^2 - R^2) is the regular triangulation;
    each tetrahedron's power vertex solves 2 (x_k - x_a) . v = p_k - p_a; the face of an edge
    (i, j) is the polygon of the vertices of the tetrahedra around it (kept where that ring
    closes: every other vertex of the ring in exactly two of its tetrahedra)."""
    from scipy.spatial import ConvexHull

    p = (x**2).sum(axis=1) - r**2
    hull = ConvexHull(np.column_stack([x, p]))
    tets = hull.simplices[hull.equations[:, 3] < 0]
    verts = np.array([np.linalg.solve(2 * (x[t[1:]] - x[t[0]]), p[t[1:]] - p[t[0]]) for t in tets])
    ring: dict = {}
    for k, t in enumerate(tets):
        for a_ in range(4):
            for b_ in range(a_ + 1, 4):
                ring.setdefault(tuple(sorted((int(t[a_]), int(t[b_])))), []).append(k)
    faces = {}
    for (i, j), ks in ring.items():
        others = np.concatenate([[v for v in tets[k] if v not in (i, j)] for k in ks])
        if len(ks) < 3 or np.any(np.unique(others, return_counts=True)[1] != 2):
            continue
        v = verts[ks]
        u = (x[j] - x[i]) / np.linalg.norm(x[j] - x[i])
        e1 = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        c = v.mean(axis=0)
        v = v[np.argsort(np.arctan2((v - c) @ e2, (v - c) @ e1))]
        cross = sum(np.cross(v[m] - c, v[(m + 1) % len(v)] - c) for m in range(len(v)))
        faces[(i, j)] = 0.5 * float(np.linalg.norm(cross))
    return faces


def test_faces_are_the_power_diagram_of_qhull():
    """``solver.face_polygons`` gives the faces of the power diagram computed by qhull
    (:func:`_power_diagram_faces`, no code shared) for every interior pair of a jittered FCC
    block of 864 spheres with radii +-10 % (radical, not plain, Voronoi), to 1e-9; no
    interior face of qhull's is missing from the pair list; the off-axis and empty faces are
    there (second-shell pairs). The part within R of the axis is the exact polygon-disk
    intersection (a Monte Carlo check on a few faces is in the next assertion)."""
    from particlebed.network.solver import face_polygons, find_pairs

    rng = np.random.default_rng(1)
    n, a = 6, np.sqrt(2.0)
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    x = np.array(
        [
            (np.array([p, q, s]) + b) * a
            for p in range(n)
            for q in range(n)
            for s in range(n)
            for b in base
        ]
    )
    x += rng.normal(0, 0.04, x.shape)
    r = 0.5 * (1 + rng.uniform(-0.1, 0.1, len(x)))
    i, j, _ = find_pairs(x, r, 1.0)
    dist = np.linalg.norm(x[j] - x[i], axis=1)
    rmin = np.minimum(r[i], r[j])
    f = face_polygons(
        x, r, i, j, cap_m=dist, clip_radius_m=rmin, box_lo_m=x.min(0) - 0.6, box_hi_m=x.max(0) + 0.6
    )
    ref = _power_diagram_faces(x, r)
    inner = np.all((x > x.min(0) + 1.5) & (x < x.max(0) - 1.5), axis=1)
    sel = np.flatnonzero(inner[i] & inner[j])
    expected = np.array([ref.get((int(i[k]), int(j[k])), 0.0) for k in sel])
    np.testing.assert_allclose(f.area_m2[sel], expected, rtol=1e-9, atol=1e-12)
    listed = set(zip(i.tolist(), j.tolist(), strict=True))
    assert all(key in listed for key in ref if inner[key[0]] and inner[key[1]])
    assert (f.area_m2[sel] == 0).sum() > 50  # pairs in the list that are not neighbours
    assert ((f.area_m2[sel] > 0) & ~f.surrounds_axis[sel]).sum() > 20  # off-axis faces
    # the part within R of the axis, by Monte Carlo over the plane's points that qhull's
    # power diagram gives to (i, j): nearer in power to i and j than to every other sphere
    for k in sel[f.surrounds_axis[sel]][:3]:
        u = (x[j[k]] - x[i[k]]) / dist[k]
        e1 = np.cross(u, [1.0, 0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        s_ij = (dist[k] ** 2 + r[i[k]] ** 2 - r[j[k]] ** 2) / (2 * dist[k])
        pts = rng.uniform(-rmin[k], rmin[k], (40000, 2))
        pts = pts[np.hypot(pts[:, 0], pts[:, 1]) < rmin[k]]
        y = x[i[k]] + s_ij * u + pts[:, :1] * e1 + pts[:, 1:] * e2
        power = ((y[:, None, :] - x[None]) ** 2).sum(-1) - r**2
        rest = np.delete(power, [i[k], j[k]], axis=1).min(axis=1)
        own = power[:, i[k]] <= rest  # on the plane, power to i and to j are equal
        mc = own.mean() * np.pi * rmin[k] ** 2
        assert f.disk_area_m2[k] == pytest.approx(mc, abs=0.02 * np.pi * rmin[k] ** 2)
    # the face's angle on the film's circles (the radial tubes' weights), against points on
    # each circle that the power diagram gives to the pair
    from particlebed.network.conductances import film_nodes

    t_in, _, t_out, _ = film_nodes()
    rows = np.concatenate([sel[f.surrounds_axis[sel]][:4], sel[~f.surrounds_axis[sel]][:2]])
    g = face_polygons(x, r, i, j, cap_m=dist, clip_radius_m=rmin, box_lo_m=x.min(0) - 0.6,
                      box_hi_m=x.max(0) + 0.6, faces_of=rows,
                      nodes=(np.zeros(i.size), 0.0, t_in, t_out))  # fmt: skip
    phi = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    ring = np.cos(phi)[:, None], np.sin(phi)[:, None]
    for row, k in enumerate(rows):
        u = (x[j[k]] - x[i[k]]) / dist[k]
        e1 = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        s_ij = (dist[k] ** 2 + r[i[k]] ** 2 - r[j[k]] ** 2) / (2 * dist[k])
        rc = np.sqrt(f.disk_area_m2[k] / np.pi) if f.surrounds_axis[k] else 0.0
        radii = [rc * t_in, rc + (g.outer_radius_m[row] - rc) * t_out]
        for cover, rads in zip((g.cover_inner[row], g.cover_outer[row]), radii, strict=True):
            for c, rad in list(zip(cover, rads, strict=True))[::3]:
                y = x[i[k]] + s_ij * u + rad * (ring[0] * e1 + ring[1] * e2)
                power = ((y[:, None, :] - x[None]) ** 2).sum(-1) - r**2
                rest = np.delete(power, [i[k], j[k]], axis=1).min(axis=1)
                assert c == pytest.approx(np.mean(power[:, i[k]] <= rest), abs=2e-3)


def test_sc_block_cells_are_closed_by_the_box():
    """The cells of an SC block's outer spheres are closed by the block's faces, so every
    sphere has the lattice's porosity 1 - pi/6 (the box faces come from each outer sphere's
    mirror image) and the whole block conducts as its bulk."""
    pk = _sc(4)
    geom = pair_geometry(pk, SILICA)
    np.testing.assert_allclose(geom.sphere_porosity, 1 - np.pi / 6, rtol=1e-9)
    np.testing.assert_allclose(geom.face_area_m2[geom.face_area_m2 > 1e-12 * D**2], D**2, 1e-9)


# ---------------------------------------------------------------- the gas film


def test_film_integral_is_its_closed_form_and_has_the_log_asymptotics():
    """The parabolic film pi k_g R_eq ln((r_c^2 + R_eq(delta + 2g)) / (a^2 + R_eq(delta + 2g)))
    equals the integral of 2 pi r k_g / (delta + r^2/R_eq + 2g) (quad), and for two equal
    spheres at a small continuum gap with r_c = R it tends to pi k_g R ln(R / delta)
    (physics.md section 5: the pair conductance of nearly touching spheres)."""
    kg = 0.026
    for delta, g, a in ((1e-3 * R, 0.0, 0.0), (0.0, 1.5e-7, 5e-7), (0.05 * R, 2e-6, 0.0)):
        num = quad(lambda r, dl=delta, gg=g: 2 * np.pi * r * kg / (dl + r**2 / R + 2 * gg), a, R)[0]
        assert film_integral(kg, g, delta, R, a, R) == pytest.approx(num, 1e-10)
    for delta in (1e-4 * R, 1e-6 * R):
        assert film_integral(kg, 0.0, delta, R, 0.0, R) / (np.pi * kg * R * np.log(R / delta)) == (
            pytest.approx(1.0, abs=1.01 / np.log(R / delta))
        )


def test_outer_film_is_the_radial_tube_over_the_face():
    """The parabolic film plus the outer part is the gas of the radial tubes (quad), unequal
    radii too: per face area at distance r from the axis k_g / L with L = Lambda_i + Lambda_j,
    Lambda_i = rho_i^2 (rho_i - R_i) / (s_i R_i) (the shell from R_i to rho_i over the solid
    angle dA s_i / rho_i^3), times (1 + 2 g / l) with the Knudsen model (l = rho_i - R_i +
    rho_j - R_j) or plus g (rho_i^3 / (s_i R_i^2) + rho_j^3 / (s_j R_j^2)) with the jump model;
    a hand-made pair has the disk of r_c as its face. Near the axis the tube is the lens gap."""
    kg, g = 0.026, 1.5e-6
    for ri, rj, gap, a, rc in ((R, R, 0.0, 5e-7, 0.9 * R), (R, 0.6 * R, 0.02 * R, 0.0, 0.6 * R)):
        d = ri + rj + gap
        geom = PairGeometry(
            *(np.array([v]) for v in (0, 1, ri, rj, gap, gap == 0, a, rc)),
            offset_m=np.array([[0.0, 0.0, d]]),
            face_area_m2=np.array([d**2]),
            porosity=np.array([0.4]),
        )
        si = (d**2 + ri**2 - rj**2) / (2 * d)
        sj = d - si
        req = 2 * ri * rj / (ri + rj)

        def tube(r, model, ri=ri, rj=rj, si=si, sj=sj):
            pi_, pj_ = np.hypot(r, si), np.hypot(r, sj)
            lam = pi_**2 * (pi_ - ri) / (si * ri) + pj_**2 * (pj_ - rj) / (sj * rj)
            if model == "jump":
                return lam + g * (pi_**3 / (si * ri**2) + pj_**3 / (sj * rj**2))
            return lam * (1 + 2 * g / (pi_ - ri + pj_ - rj))

        base = film_integral(kg, g, gap, req, a, rc)
        for model in ("jump", "knudsen"):
            exact = quad(lambda r, m=model: 2 * np.pi * r * kg / tube(r, m), a, rc, limit=200)[0]
            assert base + outer_film(kg, g, geom, model)[0] == pytest.approx(exact, 1e-4)
        # near the axis of a contact: the lens gap, l = h, no jump factor
        if gap == 0.0:
            from particlebed.network.conductances import radial_tube

            r = np.array([[1e-3 * R]])
            length, pore, jump = radial_tube(r, geom)
            h = ri - np.sqrt(ri**2 - r**2) + rj - np.sqrt(rj**2 - r**2)
            assert length[0, 0] == pytest.approx(h[0, 0], rel=1e-5)
            assert pore[0, 0] == pytest.approx(h[0, 0], rel=1e-5)
            assert jump[0, 0] == pytest.approx(1, 1e-5)


def test_a_dem_overlap_does_not_change_a_contact():
    """A softened DEM bed leaves touching spheres overlapping by up to 0.02 D; the pair is a
    JKR contact either way, and its conductance must not depend on the overlap (the film's
    pore size is taken for spheres meeting at a point)."""
    h = []
    for overlap in (0.0, 0.005, 0.02):
        x = np.array([[2 * R, 2 * R, R], [2 * R, 2 * R, R + D * (1 - overlap)]])
        pk = Packing(x, np.full(2, R), (4 * R, 4 * R, 4 * R))
        geom = pair_geometry(pk, SILICA)
        assert geom.contact.all()
        h.append(pair_conductances(geom, 1.37, 0.026, 1.5e-7).total_W_K[0])
    assert max(h) / min(h) < 1.01


# ---------------------------------------------------------------- the near-contact problem


def test_inner_problem_neck_alone_is_holm():
    """Two half-spaces joined by an isothermal disk of radius a and nothing else conduct
    2 k_s a (Holm): the collocation gives it to 2e-5 (thick film: c huge)."""
    for s_a in (0.01, 1.0):
        f, f_neck, _ = solve_inner(1e14, s_a, 30 * s_a)
        assert f_neck == pytest.approx(2 * s_a, 2e-5)


def test_inner_problem_thick_film_is_the_film_integral():
    """Where the film limits (c^2 >> x), the solid's spreading is negligible and the flux is
    the film integral pi ln((x^2 + c^2)/c^2)."""
    f, _, _ = solve_inner(1e6, 0.0, 10.0)
    assert f == pytest.approx(np.pi * np.log((100 + 1e6) / 1e6), 2e-3)


def test_touching_spheres_grow_like_pi_ln_alpha_squared():
    """Batchelor & O'Brien (1977): for touching spheres in continuum gas the pair conductance
    grows like pi k_g R ln(alpha^2) as alpha = k_s / k_g grows: in scaled units, F(x) at
    x = alpha r_c / R_eq rises by 2 pi ln 10 per decade of alpha."""
    f3 = solve_inner(0.0, 0.0, 1e3)[0]
    f4 = solve_inner(0.0, 0.0, 1e4)[0]
    assert (f4 - f3) / (2 * np.pi * np.log(10)) == pytest.approx(1.0, abs=0.02)


def test_the_table_interpolates_the_inner_problem():
    """The shipped table (python -m particlebed.network.inner) against direct solves between
    its nodes, over the range the paper's beds need: within 1 %."""
    rng = np.random.default_rng(11)
    for _ in range(6):
        c2 = 10 ** rng.uniform(-1, 3)
        s_a = 10 ** rng.uniform(-2, 0)
        x = 10 ** rng.uniform(0.8, 2.5)
        eta, _ = inner_eta(np.array([c2]), np.array([s_a]), np.array([x]))
        f = solve_inner(c2, s_a, x)[0]
        assert eta[0] * regularised_conductance(c2, s_a, x) == pytest.approx(f, rel=0.01)


def test_spreading_lowers_the_pair_below_the_plain_film():
    """The solid's spreading resistance (inner problem) and the body keep the pair below the
    neck + film integral, more so at high pressure (thin jump layer) than at 20 Torr."""
    geom = pair_geometry(_sc(2), SILICA)
    c = geom.contact
    ratios = []
    for g in (1.5e-7, 5.7e-6):
        pc = pair_conductances(geom, 1.37, 0.026, g)
        plain = 2 * 1.37 * geom.neck_radius_m + film_integral(
            0.026, g, 0.0, geom.equivalent_radius_m, geom.neck_radius_m, geom.cutoff_radius_m
        )
        ratios.append(float(np.mean(pc.total_W_K[c] / plain[c])))
    assert ratios[0] < ratios[1] < 1.0


# ---------------------------------------------------------------- against the exact SC array


#: Effective conductivity k / k_g of a simple-cubic array of spheres (k_s / k_g = 10, 100) at
#: solid fraction f, by Rayleigh's multipole method as extended by McPhedran & McKenzie (1978)
#: (``physics/lattice_multipole.py``, which shares no code with the network; docs/conduction.md).
def test_cubic_arrays_against_the_multipole_solution():
    """Non-touching SC, BCC and FCC arrays, continuum gas: the network of the infinite array
    (k_zz = sum over the middle sphere's pairs of H d_z^2 / 2V) against the exact multipole
    solution (physics/lattice_multipole.py). C and q of the matrix term were fitted to these
    24 cases (benchmarks/network_lattices.py, docs/network.md); this guards the fit: within
    3 % at k_s / k_g = 100 and 8 % at 10, and a lower bound (4-38 % low) without the matrix."""
    import importlib.util
    from pathlib import Path

    from particlebed.physics.lattice_multipole import cubic_multipole

    path = Path(__file__).parents[1] / "benchmarks" / "network_lattices.py"
    spec = importlib.util.spec_from_file_location("network_lattices", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    for lattice, f in (("sc", 0.45), ("bcc", 0.55), ("fcc", 0.65)):
        pk = bench.lattice_block(lattice, f, 330e-6, cells=3)
        for ratio, tol in ((100.0, 0.03), (10.0, 0.08)):
            exact = cubic_multipole(lattice, f, ratio, 1.0).ratio_to_matrix
            k, _ = bench.network_k(pk, ratio, 1.0, None)
            bare, _ = bench.network_k(pk, ratio, 1.0, 0.0)
            assert k == pytest.approx(exact, rel=tol)
            assert 0.6 * exact < bare < 0.97 * exact


# ---------------------------------------------------------------- inputs and the command


def test_inputs_are_checked_before_any_work():
    pk = _sc(3)
    for kwargs in (
        {"directions": "w"},
        {"directions": "xx"},
        {"cutoff": 1.5},
        {"max_gap_D": 0.0},
        {"gas_model": "nope"},
        {"solver": "lu"},
    ):
        with pytest.raises(ParameterError):
            network_conductivity(pk, SILICA, **kwargs)
    with pytest.raises(ParameterError):
        network_conductivity(pk, SILICA, temperatures_K=5000.0)
    with pytest.raises(ParameterError):
        network_conductivity(pk, SILICA, pressures_Pa=-1.0)
    with pytest.raises(ParameterError, match="fits in"):
        network_conductivity(pk, SILICA, max_memory_bytes=1000)


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "particlebed.cli.main", "network", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


def test_cli_refuses_bad_input_in_one_line():
    for args in (
        ["--structure", "sc", "-D", "330um", "-P", "-5torr"],
        ["--structure", "sc", "-D", "330um", "--direction", "q"],
        ["--structure", "sc"],
        ["no_such_file.csv"],
        ["--structure", "sc", "-D", "330um", "--max-memory", "1e-9"],
    ):
        p = _cli(*args)
        assert p.returncode == 2, (args, p.stderr)
        assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr


def test_cli_writes_json_csv_vtp_and_figure(tmp_path):
    from particlebed.io.packing import write_csv

    sc = _sc(4)  # shifted into a box that holds the whole spheres (the reader checks walls)
    box = tuple(b + 2 * R for b in sc.box_m)
    path = write_csv(Packing(sc.positions_m + R, sc.radii_m, box), tmp_path / "sc.csv")
    out = tmp_path / "net"
    p = _cli(
        str(path),
        "-T",
        "27C",
        "-P",
        "20torr,760torr",
        "--direction",
        "x,z",
        "--out",
        str(out),
        "--json",
    )
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert len(d["cases"]) == 4 and d["n_spheres"] == 125
    for name in ("results.json", "results.csv", "network.vtp", "profiles.png"):
        assert (out / name).stat().st_size > 0
    header = (out / "results.csv").read_text().splitlines()[0]
    assert "k_sg_W_mK" in header and "direction" in header
    vtp = (out / "network.vtp").read_text()
    assert 'NumberOfLines="' in vtp and "heat_flow_z_W" in vtp and "temperature_x_K" in vtp
    # the same arrays in OpenPNM's naming: the graph and a heat balance that closes
    arrays = np.load(out / "network.npz")
    conns = arrays["throat.conns"]
    assert arrays["pore.coords"].shape == (125, 3) and conns.shape[1] == 2
    t, g = arrays["pore.temperature_z_K"], arrays["throat.conductance_W_K"]
    q = g * (t[conns[:, 0]] - t[conns[:, 1]])
    assert arrays["throat.heat_flow_z_W"] == pytest.approx(q, rel=1e-9, abs=1e-15)


def test_k_eff_is_named_and_taken_as_in_the_study():
    """The network's k_eff_W_mK (k_total_W_mK, its old name, holds the same) adds k_r at T0,
    as the study's rows do (it took T0 + 0.5 K)."""
    from particlebed.physics.radiation import radiative_conductivity

    r = network_conductivity(_sc(6), SILICA, "N2", 700.0, 101325.0, directions="z")
    (c,) = r.cases
    assert c.k_r_W_mK == radiative_conductivity(700.0, 330e-6, SILICA.emissivity_at(700.0))
    assert c.k_eff_W_mK == c.k_total_W_mK == c.k_sg_W_mK + c.k_r_W_mK


def test_the_tables_refinement_is_the_not_a_knot_spline():
    """The near-contact table is refined by the not-a-knot cubic spline, made and applied in a
    fixed order (scipy's RegularGridInterpolator 'cubic' solves with LAPACK, and in scipy 1.17
    is another interpolant, 5e-5 away): against scipy's make_interp_spline, axis by axis."""
    from scipy.interpolate import make_interp_spline

    from particlebed.network.inner import _apply_along, spline_matrix

    x = np.arange(13) * 0.5
    y = np.sin(x) * np.exp(0.3 * x)
    f = np.linspace(x[0], x[-1], 49)
    w = spline_matrix(x, f)
    np.testing.assert_allclose(w @ y, make_interp_spline(x, y, k=3)(f), atol=1e-13)
    v = np.sin(x)[:, None] * np.cos(0.7 * x)[None, :]
    two = _apply_along(spline_matrix(x, f), _apply_along(spline_matrix(x, f), v, 0), 1)
    ref = make_interp_spline(x, make_interp_spline(x, v, k=3, axis=0)(f), k=3, axis=1)(f)
    np.testing.assert_allclose(two, ref, atol=1e-13)


def test_slabs_that_would_share_a_sphere_are_refused():
    """Isothermal slabs thicker than half the bed would hold a sphere at both temperatures:
    refused with the bed's extent, not solved."""
    from particlebed.network import ConditionGrid, NetworkOptions

    pk = _sc(3)  # four layers, 3 D apart end to end
    with pytest.raises(ParameterError, match=r"plate.*half the bed's centre extent along z \(3 D"):
        network_conductivity(pk, ConditionGrid(), NetworkOptions(plate_D=2.5), SILICA)
    with pytest.raises(ParameterError, match="along x"):
        network_conductivity(pk, ConditionGrid(), NetworkOptions(plate_D=2.5, directions="x"))
    ok = network_conductivity(pk, ConditionGrid(), NetworkOptions(plate_D=0.5), SILICA)
    assert ok.flux_imbalance < 1e-8


def test_faces_do_not_depend_on_the_threads():
    """The face kernel runs in blocks of pairs over numba's threads; each face is computed
    alone, so one thread and two give the same faces and coverage, bit for bit."""
    import numba

    from particlebed.network.conductances import film_nodes
    from particlebed.network.solver import face_polygons, find_pairs

    rng = np.random.default_rng(2)
    x = rng.uniform(0, 12, (1500, 3))
    r = np.full(len(x), 0.5)
    i, j, _ = find_pairs(x, r, 1.0)
    assert i.size > 3 * 4096  # several blocks
    dist = np.linalg.norm(x[j] - x[i], axis=1)
    t_in, _, t_out, _ = film_nodes()
    kw = dict(cap_m=dist, clip_radius_m=np.minimum(r[i], r[j]), box_lo_m=x.min(0) - 0.5,
              box_hi_m=x.max(0) + 0.5, nodes=(np.zeros(i.size), 0.0, t_in, t_out))  # fmt: skip
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = face_polygons(x, r, i, j, **kw)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = face_polygons(x, r, i, j, **kw)
    finally:
        numba.set_num_threads(before)
    for name in ("area_m2", "disk_area_m2", "surrounds_axis", "cover_inner", "cover_outer"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
