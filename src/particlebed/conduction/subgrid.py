"""Subgrid contacts: the neck and the thin gas film near a contact as one coupling of two caps.

Near a contact between two spheres (radii R1, R2, JKR neck radius a) the scales that the cube
mesh would have to resolve are far below a sphere: the neck itself (a/R = 0.3-0.8 %), and the
gas film around it, h(r) = (r^2 - a^2)/(2 R*) thin (R* = R1 R2 / (R1 + R2)). The subgrid model
does not mesh them. Each sphere is cut by a plane where its cross-section has the radius b
(the *cap*, b = ``cap_radius_R`` x min(R1, R2)); the flat disk between the two caps is left out
of the mesh, and every point x of one cap is joined to the point opposite it on the other cap
by a conductance h per area (the interface term h int (u_1 - u_2)^2 dA, like a Kapitza
interface across the gap). Outside r = b the mesh resolves the spheres and the gas film as
before. Pairs of spheres that do not touch but are closer than ``subgrid_gap_D`` are treated
the same way, with a = 0 and the film h(r) = gap + r^2/(2 R*).

h follows from the inner asymptotic problem, not from a fit. At r << R each sphere is a
half-space of conductivity k_s and the film between them is locally a parallel gap, whose
conductance per area is the gas model's k_g / (h(r) + 2 g) (the Knudsen model gives exactly
this across a gap, and so does the jump model). By antisymmetry the midplane is at the mean
temperature, so each side is the half-space z > 0 with, on z = 0,

* problem I (the real contact): T = 0 on the neck r < a, and a film flux H(r) T for r > a,
  1 / H = (h/2 + g) / k_g - (h/2) / k_s (the half film, less the solid layer of the same
  thickness that the flat half-space counts; exact to first order in the slope h'(r));
* problem II (what the mesh sees): the flux H_c T on the cap r < b, the same film beyond it,
  with 1 / H_c = 1 / (2 h) - t / k_s (the coupling, per side 2 h, less the solid layer
  t = h(b)/2 between the midplane and the mesh's cap plane, which the flat half-space counts);

and the far field T = 1 on a box of edge ``far_factor`` x b. h is chosen so that II draws the
same heat from the far field as I: seen from outside the cap the two differ only by terms
that decay away from it, and the mesh, which resolves everything outside the cap in both,
gets what the resolved contact gives. In vacuum and for a << b this is the closed form
1 / (4 k_s a) = 1 / (H_c pi b^2) + 8 / (3 pi^2 k_s b): the neck's constriction, less the
spreading from a (nearly) uniform-flux disk that the mesh itself resolves (tested). With gas
the film and the neck interact inside b (where k_g R / r > k_s the film shorts the solid's
spreading), which is why h is solved for and not summed from the two.

Why a coupling of opposite points and not one temperature per cap: an isothermal cap shorts
the temperature gradient along it (the spheres beside a contact that is parallel to the heat
flow carry that gradient), which put an SC cell of non-touching spheres at k_s/k_g = 10 1.5 %
high; opposite points at equal temperature exchange nothing, as the real film does.

The axisymmetric problems are solved with P1 triangles on tensor grids graded geometrically
towards the neck rim (problem I, to a/2000) and the cap rim (problem II); problem II for every
h at once from one factorisation (Woodbury: the coupling touches only the cap's nodes); h to
1e-7 by Brent's method. Second order: the solver extrapolates the grid and the grid halved.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from particlebed.physics.gas_models import KNUDSEN, GasModel

#: Default cap radius b / R (R the smaller sphere of the pair).
CAP_RADIUS_R = 0.3


@dataclass(frozen=True)
class ContactPair:
    """Geometry of one contact class, lengths in D: sphere radii, neck radius a (0: a gap)
    or, for a gap, its width ``gap_D``; cap radius b."""

    radius_1_D: float
    radius_2_D: float
    neck_radius_D: float
    cap_radius_D: float
    gap_D: float = 0.0

    def film_width(self, r: np.ndarray) -> np.ndarray:
        """Width h(r) of the gas film between the two sphere surfaces at a distance r from the
        axis (D), for r beyond the neck: exact for two spheres."""
        r = np.asarray(r, float)
        r1, r2, a = self.radius_1_D, self.radius_2_D, self.neck_radius_D
        s1 = np.sqrt(r1**2 - a**2) - np.sqrt(np.maximum(r1**2 - r**2, 0.0))
        s2 = np.sqrt(r2**2 - a**2) - np.sqrt(np.maximum(r2**2 - r**2, 0.0))
        return self.gap_D + s1 + s2


def _graded(
    x0: float, x1: float, key: list[float], h_min: list[float], growth: float, h_max: float
):
    """Nodes from x0 to x1 with spacing min_k(h_k + growth |x - key_k|), capped at h_max,
    hitting every key point in (x0, x1] exactly."""
    stops = sorted({x0, x1, *[k for k in key if x0 < k < x1]})
    nodes = [x0]
    for lo, hi in zip(stops[:-1], stops[1:], strict=True):
        seg = [lo]
        while True:
            x = seg[-1]
            h = min(min(hk + growth * abs(x - k) for k, hk in zip(key, h_min, strict=True)), h_max)
            if x + 1.5 * h >= hi:
                break
            seg.append(x + h)
        seg = np.array(seg[1:] + [hi])
        # stretch so that the last interval is no smaller than its neighbour
        nodes += list(lo + (seg - lo) * (hi - lo) / (seg[-1] - lo))
    return np.array(nodes)


class _Grid:
    """P1 triangles on the tensor grid [0, L]^2 in (r, z), graded geometrically towards the
    ``keys`` on z = 0 (down to ``key / refine``), with the far boundary r = L, z = L."""

    def __init__(
        self, keys: list[float], refine: float, L: float, resolution: float, a: float, b: float
    ) -> None:
        growth = 0.25 / resolution
        keys, hmins = [*keys, b], [k / refine / resolution for k in keys] + [b / 200 / resolution]
        r = _graded(0.0, L, keys, hmins, growth, L / 12 / resolution)
        z = _graded(0.0, L, [0.0], [min(hmins)], growth, L / 12 / resolution)
        nr, nz = r.size, z.size
        R, Z = np.meshgrid(r, z, indexing="ij")
        self.points = np.vstack([R.ravel(), Z.ravel()])
        idx = np.arange(nr * nz).reshape(nr, nz)
        i0, i1 = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
        i2, i3 = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
        tris = np.hstack([np.vstack([i0, i1, i2]), np.vstack([i0, i2, i3])])
        self.K = _axisymmetric_stiffness(self.points, tris)
        self.n = nr * nz
        self.surface = idx[:, 0]  # nodes on z = 0, in order of r
        self.far = np.unique(np.concatenate([idx[-1, :], idx[:, -1]]))
        self.neck = self.surface[r <= a * (1 + 1e-12)] if a > 0 else np.zeros(0, int)
        self.cap = self.surface[r <= b * (1 + 1e-12)]
        # Gauss points on every surface segment, for the film term
        xg, wg = np.polynomial.legendre.leggauss(6)
        lo, hi = r[:-1], r[1:]
        self.seg = (lo, hi)
        self.gauss = (
            0.5 * (hi - lo)[:, None] * (xg[None, :] + 1) + lo[:, None],
            0.5 * (hi - lo)[:, None] * wg[None, :],
        )

    def film_matrix(self, per_area: np.ndarray, r_from: float, r_to: float = np.inf):
        """sum over the surface segments between ``r_from`` and ``r_to`` of
        int H(r) phi_i phi_j r dr; H given at the Gauss points (segments x points)."""
        lo, hi = self.seg
        rg, wg = self.gauss
        s = (rg - lo[:, None]) / (hi - lo)[:, None]  # local coordinate 0..1
        keep = (lo >= r_from * (1 - 1e-12)) & (hi <= r_to * (1 + 1e-12))
        w = np.where(keep[:, None], per_area * rg * wg, 0.0)
        m00 = (w * (1 - s) ** 2).sum(1)
        m11 = (w * s**2).sum(1)
        m01 = (w * s * (1 - s)).sum(1)
        i, j = self.surface[:-1], self.surface[1:]
        rows = np.concatenate([i, j, i, j])
        cols = np.concatenate([i, j, j, i])
        vals = np.concatenate([m00, m11, m01, m01])
        return sp.csr_matrix((vals, (rows, cols)), shape=(self.n, self.n))


class InnerProblem:
    """The two axisymmetric half-space problems of one contact class (module docstring), each
    on its own grid: problem I graded towards the neck rim (to a / 2000), problem II towards
    the cap rim. ``resolution`` divides every grid spacing (2 halves them)."""

    def __init__(self, pair: ContactPair, far_factor: float = 6.0, resolution: float = 1.0) -> None:
        a, b = pair.neck_radius_D, pair.cap_radius_D
        if not 0.0 <= a < b:
            raise ValueError(f"the cap radius b = {b:g} D must exceed the neck radius a = {a:g} D")
        self.pair = pair
        L = far_factor * b
        self.I = _Grid([a] if a > 0 else [], 2000.0, L, resolution, a, b)
        self.II = _Grid([], 200.0, L, resolution, 0.0, b)

    def _film_per_area(
        self, grid: _Grid, k_s: float, k_g: float, g: float, gas_model: GasModel = KNUDSEN
    ) -> np.ndarray:
        """H(r) at the Gauss points: the half film to the midplane (length w / 2 + g_gap,
        :meth:`GasModel.gap_jump_distance`), less the solid layer of the same thickness that
        the flat half-space counts (module docstring)."""
        rg = grid.gauss[0]
        if k_g <= 0.0:
            return np.zeros_like(rg)
        half = 0.5 * self.pair.film_width(rg)
        return 1.0 / ((half + gas_model.gap_jump_distance(g)) / k_g - half / k_s)

    def contact_heat(
        self,
        k_s: float,
        k_g: float = 0.0,
        jump_distance_D: float = 0.0,
        gas_model: GasModel = KNUDSEN,
    ) -> float:
        """Problem I: the heat (W/m K x D, per radian) that the real contact (the neck at the
        midplane temperature, the film beyond it) draws from the far field at 1."""
        from particlebed.numerics import EnvelopeCholesky

        G, a = self.I, self.pair.neck_radius_D
        film = self._film_per_area(G, k_s, k_g, jump_distance_D, gas_model)
        A = k_s * G.K + G.film_matrix(film, a)
        fixed = np.concatenate([G.neck, G.far])  # a gap has no neck: the film alone
        u = np.zeros(G.n)
        u[G.far] = 1.0
        free = np.ones(G.n, bool)
        free[fixed] = False
        lu = EnvelopeCholesky(A[free][:, free])  # the same numbers on every CPU
        u[free] = lu.solve(-(A[free][:, fixed] @ u[fixed]))
        return float((A @ u)[G.far].sum())

    def cap_conductance(
        self,
        k_s: float,
        k_g: float = 0.0,
        jump_distance_D: float = 0.0,
        rtol: float = 1e-7,
        gas_model: GasModel = KNUDSEN,
    ) -> float:
        """h (W/m K per D, i.e. W/m^2 K times D): the conductance per area that joins each
        point of one cap to the point opposite it on the other cap, such that problem II (the
        caps so joined, the film beyond them) draws the same heat from the far field as the
        real contact (problem I). ``k_s``, ``k_g`` in W/m K, the jump distance g in D (0: no
        jump; with ``k_g = 0`` the solid alone). Per side the cap sees 2 h to the midplane.
        ``gas_model``: the film's gap law (:meth:`GasModel.gap_jump_distance`)."""
        from scipy.optimize import brentq

        target = self.contact_heat(k_s, k_g, jump_distance_D, gas_model)
        heat = self._cap_response(k_s, k_g, jump_distance_D, gas_model)
        b = self.pair.cap_radius_D
        shorted = heat(np.inf)
        if not target < shorted:
            raise ValueError(
                f"the cap (b = {b:g} D) cannot carry the contact: shorted to the midplane it "
                f"draws {shorted:.6g}, the contact {target:.6g}; choose a larger cap"
            )
        lo, hi = np.log(1e-6 * k_s / b), np.log(1e8 * k_s / b)
        if heat(np.exp(lo)) > target:
            return 0.0
        x = brentq(lambda t: heat(np.exp(t)) / target - 1.0, lo, hi, xtol=rtol, rtol=rtol)
        # per side, the flat half-space's cap lies on the midplane, the mesh's cap a height t
        # above it (where the sphere's cross-section is b): 1 / H = 1 / (2 h) - t / k_s
        H = float(np.exp(x))
        t = 0.5 * float(self.pair.film_width(np.array([b]))[0])
        return H / (2.0 * (1.0 + H * t / k_s))

    def _cap_response(self, k_s: float, k_g: float, jump_distance_D: float, gas_model: GasModel):
        """heat(H): problem II's heat from the far field for the per-area conductance H from
        the flat cap to the midplane, by the Woodbury identity on one factorisation (the
        coupling touches only the cap nodes). Its linear algebra is particlebed.numerics'
        (a fixed order of operations: the same h on every CPU)."""
        from particlebed.numerics import EnvelopeCholesky, dense_solve, dot, matmul

        G, b = self.II, self.pair.cap_radius_D
        film = self._film_per_area(G, k_s, k_g, jump_distance_D, gas_model)
        A = k_s * G.K + G.film_matrix(film, b)
        M = G.film_matrix(np.ones_like(G.gauss[0]), 0.0, r_to=b)  # cap mass, per area
        free = np.ones(G.n, bool)
        free[G.far] = False
        fidx = np.nonzero(free)[0]
        pos = np.searchsorted(fidx, G.cap)  # cap nodes among the free ones
        lu = EnvelopeCholesky(A[free][:, free])
        y0 = lu.solve(-(A[free][:, G.far] @ np.ones(G.far.size)))
        E = np.zeros((fidx.size, pos.size))
        E[pos, np.arange(pos.size)] = 1.0
        Z = lu.solve(E)
        S = Z[pos, :]
        Mc = M[G.cap][:, G.cap].toarray()
        cx = np.asarray(A[G.far][:, free].sum(axis=0)).ravel()
        c0 = float(A[G.far][:, G.far].sum())
        q_y0, q_Z = dot(cx, y0), matmul(Z.T, cx)
        y0c = y0[pos]

        def heat(h: float) -> float:
            if np.isinf(h):  # the cap held at the midplane temperature
                xc = dense_solve(S, y0c)
            else:
                W = h * Mc
                xc = matmul(W, dense_solve(np.eye(pos.size) + matmul(S, W), y0c))
            return float(q_y0 - dot(q_Z, xc) + c0)

        return heat


def _axisymmetric_stiffness(points: np.ndarray, tris: np.ndarray) -> sp.csr_matrix:
    """int grad phi_i . grad phi_j r dr dz of P1 triangles (exact: r is linear, the gradients
    are constant, so the centroid's r times the area integrates it)."""
    x = points[:, tris]  # (2, 3, m)
    e1, e2 = x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]
    det = e1[0] * e2[1] - e1[1] * e2[0]
    area = 0.5 * np.abs(det)
    rc = x[0].mean(axis=0)
    # gradients of the barycentric functions
    g = np.empty((3, 2, tris.shape[1]))
    g[1] = np.array([e2[1], -e2[0]]) / det
    g[2] = np.array([-e1[1], e1[0]]) / det
    g[0] = -g[1] - g[2]
    rows, cols, vals = [], [], []
    for i in range(3):
        for j in range(3):
            rows.append(tris[i])
            cols.append(tris[j])
            vals.append((g[i] * g[j]).sum(0) * area * rc)
    n = points.shape[1]
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )
