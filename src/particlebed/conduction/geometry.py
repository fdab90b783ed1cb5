"""The conduction cube: spheres cut from a packing (or a lattice), with JKR necks.

Rule for the necks (documented in docs/conduction.md): every pair that touches in the packing
(overlap > -``contact_tolerance_D`` D) becomes a neck whose radius is the JKR contact radius at
the *real* modulus (zero load by default), not the overlap left by a softened DEM. The centres
are nudged, by a least-squares fit that keeps them as close as possible to where the DEM put
them, so that each contacting pair sits at the distance sqrt(R_i^2 - a^2) + sqrt(R_j^2 - a^2)
whose intersection circle has exactly that radius. Pairs that do not touch keep their gap,
widened to at least ``min_gap_D`` D so that the mesh need not resolve arbitrarily thin films.
The cube is then shifted by up to ``max_shift_D`` D (in a few trial steps) to avoid faces that
graze a sphere or cut through a neck, both of which make slivers.

:func:`cube_centres` gives the centres of several non-overlapping cubes of one bed (a grid in
the region the cube may take, the middle-most first), for averaging over a bed.
"""

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree

from particlebed.errors import ParameterError
from particlebed.physics.contact import (
    centre_distance_for_neck,
    effective_modulus,
    jkr_contact_radius,
)
from particlebed.physics.solid import SolidMaterial
from particlebed.structure.packing import Packing


@dataclass(frozen=True)
class CubeGeometry:
    """Spheres (in units of the mean diameter D, origin at the cube's lower corner) and the
    cube [0, edge]^3. ``contacts`` are index pairs with neck radii ``neck_radii_D``."""

    centres_D: np.ndarray
    radii_D: np.ndarray
    edge_D: float
    contacts: np.ndarray
    neck_radii_D: np.ndarray
    diameter_m: float
    cube_origin_m: tuple[float, float, float]
    max_nudge_D: float = 0.0
    n_gaps_widened: int = 0
    structure: str = "packing"
    neck_points_D: np.ndarray | None = None
    neck_points_radius_D: np.ndarray | None = None
    #: every sphere near the cube, also those outside it (cube coordinates, D): the pore size
    #: of the Knudsen gas model is measured to these, so the cube's faces do not cut pores
    surrounding_centres_D: np.ndarray | None = None
    surrounding_radii_D: np.ndarray | None = None

    def pore_spheres(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres and radii (D) of the spheres that bound the cube's pores: the surrounding
        spheres where known, else the cube's own."""
        if self.surrounding_centres_D is not None:
            return self.surrounding_centres_D, self.surrounding_radii_D
        return self.centres_D, self.radii_D

    def necks_for_meshing(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres and radii of every neck in or on the cube (including necks with spheres
        outside the cube that lie on a face), for the mesh size field."""
        if self.neck_points_D is not None:
            return self.neck_points_D, self.neck_points_radius_D
        return _contact_points(self.centres_D, self.radii_D, self.contacts), self.neck_radii_D

    @property
    def edge_m(self) -> float:
        return self.edge_D * self.diameter_m

    def solid_fraction_estimate(self) -> float:
        """Solid fraction of the cube (exact sphere-box volumes, necks' lenses counted twice)."""
        from particlebed.structure.volumes import sphere_box_volumes

        v = sphere_box_volumes(self.centres_D, self.radii_D, np.zeros(3), np.full(3, self.edge_D))
        return float(v.sum() / self.edge_D**3)


def jkr_neck_radius_D(
    r1_D: np.ndarray,
    r2_D: np.ndarray,
    diameter_m: float,
    material: SolidMaterial,
    load_N: np.ndarray | float = 0.0,
) -> np.ndarray:
    """JKR contact radius at the material's real modulus, in units of D."""
    reff = r1_D * r2_D / (r1_D + r2_D) * diameter_m
    e_star = effective_modulus(material.youngs_modulus_Pa, material.poisson_ratio)
    return np.asarray(jkr_contact_radius(reff, e_star, material.work_of_adhesion_J_m2, load_N)) / (
        diameter_m
    )


def _pairs(x: np.ndarray, r: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    pairs = cKDTree(x).query_pairs(2 * r.max() + reach, output_type="ndarray")
    if pairs.size == 0:
        return np.zeros((0, 2), int), np.zeros(0)
    gap = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) - r[pairs[:, 0]] - r[pairs[:, 1]]
    return pairs, gap


def set_necks(
    x: np.ndarray,
    r: np.ndarray,
    contacts: np.ndarray,
    necks: np.ndarray,
    min_gap: float,
    anchor_weight: float = 1e-3,
) -> tuple[np.ndarray, float, int]:
    """Move centres so contacts have exactly the neck radii and other gaps are >= min_gap.

    Least squares: residuals (|x_i - x_j| - d_ij) for contacts (and for non-contacts closer
    than min_gap, with target R_i + R_j + min_gap), plus ``anchor_weight`` (x - x0) to stay near
    the input. Returns the new centres, the largest displacement and the number of widened gaps.
    """
    x0 = x.copy()
    if len(contacts) == 0:
        return x0, 0.0, 0
    target = np.array(
        [centre_distance_for_neck(r[i], r[j], a) for (i, j), a in zip(contacts, necks, strict=True)]
    )
    contact_set = {(int(i), int(j)) for i, j in contacts}
    widened = 0
    pairs = contacts
    tgt = target
    for _ in range(5):  # add gaps that the nudging closes, then re-solve
        # anchored least squares; re-anchoring on the result removes the anchor's bias
        for _ in range(3):
            x = _fit_distances(x, x.copy(), pairs, tgt, anchor_weight)
        all_pairs, gap = _pairs(x, r, min_gap)
        close = [
            k
            for k, (i, j) in enumerate(all_pairs)
            if gap[k] < min_gap * (1 - 1e-6) and (int(i), int(j)) not in contact_set
        ]
        if not close:
            break
        widened += len(close)
        extra = all_pairs[close]
        for i, j in extra:
            contact_set.add((int(i), int(j)))
        pairs = np.vstack([pairs, extra])
        tgt = np.concatenate([tgt, r[extra[:, 0]] + r[extra[:, 1]] + min_gap])
    return x, float(np.abs(x - x0).max()), widened


def _fit_distances(
    x: np.ndarray, anchor: np.ndarray, pairs: np.ndarray, tgt: np.ndarray, weight: float
) -> np.ndarray:
    """Centres with |x_i - x_j| = tgt for the pairs, staying near ``anchor`` (weight)."""
    n = len(x)
    m = len(pairs)

    def fun(flat):
        y = flat.reshape(n, 3)
        d = np.linalg.norm(y[pairs[:, 0]] - y[pairs[:, 1]], axis=1)
        return np.concatenate([d - tgt, weight * (flat - anchor.ravel())])

    def jac(flat):
        y = flat.reshape(n, 3)
        diff = y[pairs[:, 0]] - y[pairs[:, 1]]
        u = diff / np.linalg.norm(diff, axis=1)[:, None]
        rows = np.concatenate([np.repeat(np.arange(m), 6), m + np.arange(3 * n)])
        cols = np.concatenate(
            [
                np.concatenate(
                    [3 * pairs[:, [0]] + np.arange(3), 3 * pairs[:, [1]] + np.arange(3)], axis=1
                ).ravel(),
                np.arange(3 * n),
            ]
        )
        vals = np.concatenate([np.concatenate([u, -u], axis=1).ravel(), np.full(3 * n, weight)])
        return coo_matrix((vals, (rows, cols)), shape=(m + 3 * n, 3 * n)).tocsr()

    sol = least_squares(
        fun, x.ravel(), jac=jac, method="trf", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=200
    )
    return sol.x.reshape(n, 3)


def _graze_score(x: np.ndarray, r: np.ndarray, contact_points: np.ndarray, lo, hi, eps) -> int:
    """Number of spheres whose surface nearly touches a cube face and of necks near a face."""
    score = 0
    for lim in (lo, hi):
        s = np.abs(x - lim)
        score += int(np.sum(np.abs(s - r[:, None]) < eps))
        if len(contact_points):
            score += int(np.sum(np.abs(contact_points - lim) < eps))
    return score


@dataclass(frozen=True)
class CutTolerances:
    """How :func:`cube_from_packing` treats near contacts (all in D): spheres closer than
    ``contact_tolerance_D`` touch (they get a neck); the others are kept at least ``min_gap_D``
    apart; the cube is shifted by up to ``max_shift_D`` along each axis so that its faces keep
    ``graze_D`` off the spheres' surfaces."""

    contact_tolerance_D: float = 1e-3
    min_gap_D: float = 0.005
    max_shift_D: float = 0.1
    graze_D: float = 0.01


def cube_from_packing(
    packing: Packing,
    material: SolidMaterial,
    edge_D: float = 4.0,
    centre_m: tuple[float, float, float] | None = None,
    neck: str | float = "jkr",
    wall_margin_D: float = 2.0,
    tolerances: "CutTolerances | None" = None,
) -> CubeGeometry:
    """Cut the conduction cube out of ``packing`` (paper Fig. 3a).

    ``centre_m`` defaults to the middle of the bed: the lateral centre of the box and the middle
    height between ``wall_margin_D`` above the floor and ``wall_margin_D`` below the free surface.
    :func:`cube_centres` places several non-overlapping cubes in the same region.
    ``neck`` is ``"jkr"`` (zero-load JKR radius at the real modulus), ``"dem"`` (the geometric
    intersection left by the DEM) or a number (neck radius / R). ``tolerances``: how close
    spheres touch, how far apart the others are kept and how the cube is shifted off grazing
    spheres (:class:`CutTolerances`).
    """
    from particlebed.structure.analysis import free_surface_height

    tol = CutTolerances() if tolerances is None else tolerances
    contact_tolerance_D, min_gap_D = tol.contact_tolerance_D, tol.min_gap_D
    max_shift_D, graze_D = tol.max_shift_D, tol.graze_D

    d = packing.mean_diameter_m
    x = packing.positions_m / d
    r = packing.radii_m / d
    box = np.array(packing.box_m) / d
    zs = free_surface_height(packing) / d
    if centre_m is None:
        # laterally central; half-way between wall_margin_D above the floor and below the surface
        centre = np.array([box[0] / 2, box[1] / 2, zs / 2])
    else:
        centre = np.asarray(centre_m, float) / d
    lo = centre - edge_D / 2
    hi = centre + edge_D / 2
    if (
        np.any(lo[:2] < wall_margin_D - 1e-9)
        or np.any(hi[:2] > box[:2] - wall_margin_D + 1e-9)
        or (lo[2] < wall_margin_D - 1e-9 or hi[2] > zs - wall_margin_D + 1e-9)
    ):
        raise ParameterError(
            "cube",
            f"edge {edge_D:g} D at {np.round(centre, 3).tolist()} D",
            f"a cube at least {wall_margin_D:g} D from the walls and the free surface "
            f"(bed {box[0]:.3g} x {box[1]:.3g} x {zs:.3g} D)",
        )
    # spheres that can reach the (shifted) cube
    reach = edge_D / 2 + max_shift_D + r.max() + 0.5
    sel = np.all(np.abs(x - centre) < reach, axis=1)
    xs, rs = x[sel], r[sel]
    pairs, gap = _pairs(xs, rs, contact_tolerance_D)
    touching = gap < contact_tolerance_D
    contacts = pairs[touching]
    if neck == "jkr":
        necks = jkr_neck_radius_D(rs[contacts[:, 0]], rs[contacts[:, 1]], d, material)
    elif neck == "dem":
        dist = np.linalg.norm(xs[contacts[:, 0]] - xs[contacts[:, 1]], axis=1)
        r1, r2 = rs[contacts[:, 0]], rs[contacts[:, 1]]
        s = (dist**2 + r1**2 - r2**2) / (2 * dist)
        necks = np.sqrt(np.maximum(r1**2 - s**2, 0.0))
        necks = np.maximum(necks, 1e-4 * r1)
    else:
        necks = float(neck) * np.minimum(rs[contacts[:, 0]], rs[contacts[:, 1]])
    xs, nudge, widened = set_necks(xs, rs, contacts, np.atleast_1d(necks), min_gap_D)
    # contact points, for the face-grazing test
    cp = _contact_points(xs, rs, contacts)
    best, best_lo = None, lo
    for shift in _shifts(max_shift_D):
        trial = lo + shift
        sc = _graze_score(xs, rs, cp, trial, trial + edge_D, graze_D)
        if best is None or sc < best:
            best, best_lo = sc, trial
        if sc == 0:
            break
    lo = best_lo
    in_cube = np.all((cp > lo - 1e-9) & (cp < lo + edge_D + 1e-9), axis=1) if len(cp) else []
    inside = np.all((xs + rs[:, None] > lo) & (xs - rs[:, None] < lo + edge_D), axis=1)
    index = -np.ones(len(rs), int)
    index[inside] = np.arange(inside.sum())
    keep = inside[contacts[:, 0]] & inside[contacts[:, 1]] if len(contacts) else np.zeros(0, bool)
    return CubeGeometry(
        centres_D=xs[inside] - lo,
        radii_D=rs[inside],
        edge_D=float(edge_D),
        contacts=index[contacts[keep]] if len(contacts) else np.zeros((0, 2), int),
        neck_radii_D=np.atleast_1d(necks)[keep] if len(contacts) else np.zeros(0),
        diameter_m=d,
        cube_origin_m=tuple(float(v) for v in lo * d),
        max_nudge_D=nudge,
        n_gaps_widened=widened,
        structure="packing",
        neck_points_D=cp[in_cube] - lo if len(cp) else np.zeros((0, 3)),
        neck_points_radius_D=np.atleast_1d(necks)[in_cube] if len(cp) else np.zeros(0),
        surrounding_centres_D=xs - lo,
        surrounding_radii_D=rs.copy(),
    )


#: Gap between neighbouring cubes of :func:`cube_centres`, D: :func:`cube_from_packing` may
#: shift a cube by up to its ``max_shift_D`` (0.1 D) along each axis to keep its faces off the
#: spheres and necks, so cubes laid 0.2 D apart never overlap.
CUBE_GAP_D = 0.2


def cube_grid(
    extent_D: Sequence[float], edge_D: float, gap_D: float = CUBE_GAP_D
) -> tuple[int, ...]:
    """Cubes of edge ``edge_D`` that fit side by side, ``gap_D`` apart, along each axis of a
    region of ``extent_D`` (D per axis; a negative extent holds none)."""
    pitch = edge_D + gap_D
    return tuple(max(0, int(np.floor((e + gap_D) / pitch + 1e-12))) for e in extent_D)


def cube_centres(
    packing: Packing,
    edge_D: float,
    n: int,
    wall_margin_D: float = 2.0,
    gap_D: float = CUBE_GAP_D,
) -> np.ndarray:
    """Centres (m, an ``n`` x 3 array) of ``n`` non-overlapping cubes of edge ``edge_D`` D in
    ``packing``, for :func:`cube_from_packing`'s ``centre_m``.

    The allowed region is the one :func:`cube_from_packing` enforces: ``wall_margin_D`` from the
    side walls and the floor and below the free surface. A grid of as many cubes as fit in it,
    ``gap_D`` apart (:data:`CUBE_GAP_D`: a cube may still be shifted by 0.1 D), is centred in
    the region, and its cubes are taken in a fixed order: the one nearest the middle first,
    then each time the one farthest from those taken (ties: nearer the middle, then lower x,
    y, z), so that any first ``n`` are spread over the bed and a larger ``n`` adds cubes
    without moving the first ones. ``n = 1`` is the bed's central cube, the default cube of
    :func:`cube_from_packing` to the last bit (the grid's first cube whenever the grid has an
    odd number of cubes along every axis; with an even number the middle is between cubes).

    Raises :class:`ParameterError` naming ``cubes`` and the most that fit when ``n`` cubes do
    not fit (``cube`` when not even one does).
    """
    from particlebed.structure.analysis import free_surface_height

    d = packing.mean_diameter_m
    box_m = np.array(packing.box_m, float)
    zs_m = free_surface_height(packing)
    # the region's middle in m exactly as cube_from_packing computes its default (halving is
    # exact, so (L / 2) / d == (L / d) / 2 to the last bit)
    middle_m = np.array([box_m[0] / 2, box_m[1] / 2, zs_m / 2])
    extent = np.array([box_m[0] / d, box_m[1] / d, zs_m / d]) - 2 * wall_margin_D
    counts = cube_grid(extent, edge_D, gap_D)
    bed = f"{box_m[0] / d:.3g} x {box_m[1] / d:.3g} x {zs_m / d:.3g} D"
    if min(counts) == 0:
        raise ParameterError(
            "cube",
            f"edge {edge_D:g} D",
            f"a cube at least {wall_margin_D:g} D from the walls and the free surface (bed {bed})",
        )
    most = int(np.prod(counts))
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= most:
        raise ParameterError(
            "cubes",
            n,
            f"an integer from 1 to {most} (a grid of {' x '.join(map(str, counts))} "
            f"non-overlapping cubes of {edge_D:g} D, {gap_D:g} D apart, fits at least "
            f"{wall_margin_D:g} D from the walls, the floor and the free surface of this bed, "
            f"{bed})",
        )
    if n == 1:
        return middle_m[None, :]
    # doubled offsets from the middle, in pitches: integers, so every comparison is exact
    grid = np.stack(
        np.meshgrid(*[2 * np.arange(c) - (c - 1) for c in counts], indexing="ij"), -1
    ).reshape(-1, 3)
    order = _spread_order(grid, n)
    return middle_m + grid[order] * (0.5 * (edge_D + gap_D) * d)


def _spread_order(points: np.ndarray, n: int) -> list[int]:
    """Indices of ``n`` of the integer ``points``: the one nearest the origin first, then each
    time the one farthest from those taken; ties to the one nearer the origin, then the first
    in ``points``' (lexicographic) order."""
    norm = (points**2).sum(axis=1)
    order = [int(np.argmin(norm))]  # argmin: the first of equals
    nearest = ((points - points[order[0]]) ** 2).sum(axis=1)
    for _ in range(n - 1):
        # largest distance to the chosen ones, then smallest norm, then first index
        pick = int(np.lexsort((np.arange(len(points)), norm, -nearest))[0])
        order.append(pick)
        nearest = np.minimum(nearest, ((points - points[pick]) ** 2).sum(axis=1))
    return order


def _shifts(max_shift: float) -> list[np.ndarray]:
    out = [np.zeros(3)]
    if max_shift <= 0:
        return out
    rng = np.random.default_rng(1234)
    out += [rng.uniform(-max_shift, max_shift, 3) for _ in range(40)]
    return out


def _contact_points(x: np.ndarray, r: np.ndarray, contacts: np.ndarray) -> np.ndarray:
    if len(contacts) == 0:
        return np.zeros((0, 3))
    xi, xj = x[contacts[:, 0]], x[contacts[:, 1]]
    dist = np.linalg.norm(xj - xi, axis=1)
    ri, rj = r[contacts[:, 0]], r[contacts[:, 1]]
    s = (dist**2 + ri**2 - rj**2) / (2 * dist)
    return xi + (xj - xi) * (s / dist)[:, None]


def lattice_cube(
    kind: str,
    diameter_m: float,
    material: SolidMaterial | None = None,
    n_cells: int = 4,
    neck: str | float = "jkr",
    gap_D: float | None = None,
) -> CubeGeometry:
    """A lattice cube (paper Fig. 3b for ``"sc"``): ``n_cells`` cells per edge.

    With ``gap_D`` the spheres do not touch (nearest-neighbour gap in D; verification mode);
    otherwise neighbours meet in necks of the JKR radius (``neck="jkr"``, needs ``material``)
    or of ``neck`` x R.
    """
    from particlebed.structure.lattice import LATTICES

    if kind not in LATTICES:
        raise ParameterError("lattice", kind, "one of " + ", ".join(LATTICES))
    if gap_D is not None:
        dist = 1.0 + gap_D
        a = None
    else:
        if neck == "jkr":
            if material is None:
                raise ParameterError("material", None, "a material for JKR necks")
            a = float(jkr_neck_radius_D(np.array(0.5), np.array(0.5), diameter_m, material))
        else:
            a = float(neck) * 0.5
        dist = centre_distance_for_neck(0.5, 0.5, a)
    sites, nn = LATTICES[kind]
    cell = dist / nn
    edge = n_cells * cell
    from particlebed.structure.lattice import lattice_packing

    pk = lattice_packing(kind, 1.0, (n_cells + 2,) * 3, contact_distance_m=dist)
    x, r = pk.positions_m - cell, pk.radii_m  # one layer of cells around the cube
    inside = np.all((x + r[:, None] > 1e-9) & (x - r[:, None] < edge - 1e-9), axis=1)
    if a is None:
        contacts = np.zeros((0, 2), int)
        necks = np.zeros(0)
        points, point_r = np.zeros((0, 3)), np.zeros(0)
    else:
        pairs, gap = _pairs(x, r, 1e-6)
        all_contacts = pairs[gap < 1e-9]
        cp = _contact_points(x, r, all_contacts)
        on = np.all((cp > -1e-9) & (cp < edge + 1e-9), axis=1)
        points, point_r = cp[on], np.full(on.sum(), a)
        index = -np.ones(len(r), int)
        index[inside] = np.arange(inside.sum())
        both = inside[all_contacts[:, 0]] & inside[all_contacts[:, 1]]
        contacts = index[all_contacts[both]]
        necks = np.full(len(contacts), a)
    return CubeGeometry(
        centres_D=x[inside],
        radii_D=r[inside],
        edge_D=float(edge),
        contacts=contacts,
        neck_radii_D=necks,
        diameter_m=diameter_m,
        cube_origin_m=(0.0, 0.0, 0.0),
        structure=kind,
        neck_points_D=points,
        neck_points_radius_D=point_r,
        surrounding_centres_D=x,
        surrounding_radii_D=r.copy(),
    )
