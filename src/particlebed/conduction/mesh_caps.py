"""The subgrid caps of the mesher: which necks and narrow gaps become coupled caps
(``conduction/subgrid.py``), the gmsh booleans that cut them out of the spheres (fused solid,
glued caps, checks), the caps found again in the mesh, and their element sizes; used by
``conduction/mesh.py``.
"""

import sys
from contextlib import contextmanager
from typing import TYPE_CHECKING

import numpy as np

from particlebed.conduction.geometry import CubeGeometry, _pairs
from particlebed.conduction.sizing import SizeField
from particlebed.conduction.subgrid import ContactPair
from particlebed.errors import ParameterError

if TYPE_CHECKING:
    from particlebed.conduction.mesh import MeshResolution, _Elements


def _subgrid_booleans(
    g: CubeGeometry, caps: dict, z_range: tuple[float, float] | None = None
) -> tuple:
    """:func:`_subgrid_model` glued, or, if a glued result fails its check, built again
    without glue."""
    import gmsh

    try:
        return _subgrid_model(g, caps, z_range=z_range)
    except _GlueFailed as exc:
        sys.stderr.write(f"mesh: the glued booleans failed ({exc}); again without glue\n")
        name = gmsh.model.getCurrent()
        gmsh.model.remove()
        gmsh.model.add(name)
        return _subgrid_model(g, caps, False, z_range)


def _fused_model(g: CubeGeometry) -> tuple[list[int], set[int]]:
    """Spheres fused (necks meshed), cut by the cube, the cube fragmented with them: the
    volumes and the solid ones among them."""
    import gmsh

    occ = gmsh.model.occ
    L = g.edge_D
    spheres = [(3, occ.addSphere(*c, r)) for c, r in zip(g.centres_D, g.radii_D, strict=True)]
    box = occ.addBox(0, 0, 0, L, L, L)
    if spheres:
        if len(spheres) > 1:
            union, _ = occ.fuse(spheres[:1], spheres[1:])
        else:
            union = spheres
        box_copy = occ.copy([(3, box)])
        solid, _ = occ.intersect(union, box_copy)
        pieces, mapping = occ.fragment([(3, box)], solid)
        occ.synchronize()
        solid_tags = {
            t for dim, t in pieces if dim == 3 and any((dim, t) in m for m in mapping[1:])
        }
    else:
        occ.synchronize()
        solid_tags = set()
    return [t for _, t in gmsh.model.getEntities(3)], solid_tags


def _contact_caps(g: CubeGeometry, res: "MeshResolution") -> dict:
    """The caps of the subgrid model: for every contact of the cube, and every pair of spheres
    closer than ``subgrid_gap_D`` without touching, whose neck (or gap) lies within its cap
    radius of the cube: the two spheres, the axis, the neck radius a (0 for a gap) and the gap,
    the cap radius b = ``cap_radius_R`` x min(R_i, R_j), the cap centres (where each sphere's
    cross-section has the radius b), the neck (gap) centre; its link entries (contact class,
    weight): a contact has one class per set of equal radii, a gap the two classes on either
    side of its width on a grid of widths a factor :data:`GAP_CLASS_RATIO` apart, with linear
    interpolation weights in the log of the width (so that a few inner problems serve every
    gap); and the class whose film sizes its mesh."""
    x, r, L = g.centres_D, g.radii_D, g.edge_D
    i, j = g.contacts[:, 0].astype(int), g.contacts[:, 1].astype(int)
    a = np.asarray(g.neck_radii_D, float)
    gap = np.zeros(i.size)
    if res.subgrid_gap_D > 0 and len(r) > 1:
        pairs, w = _pairs(x, r, res.subgrid_gap_D)
        touching = {(int(p), int(q)) for p, q in g.contacts} | {
            (int(q), int(p)) for p, q in g.contacts
        }
        near = [
            k
            for k in range(len(pairs))
            if 0 < w[k] < res.subgrid_gap_D and (int(pairs[k, 0]), int(pairs[k, 1])) not in touching
        ]
        i = np.concatenate([i, pairs[near, 0]]).astype(int)
        j = np.concatenate([j, pairs[near, 1]]).astype(int)
        a = np.concatenate([a, np.zeros(len(near))])
        gap = np.concatenate([gap, w[near]])
    d = x[j] - x[i]
    dist = np.linalg.norm(d, axis=1)
    u = d / dist[:, None]
    b = res.cap_radius_R * np.minimum(r[i], r[j])
    if np.any(b <= 2 * a):
        raise ParameterError(
            "cap_radius_R",
            res.cap_radius_R,
            f"at least twice the largest neck radius / R "
            f"({float(np.max(2 * a / np.minimum(r[i], r[j]))):.3g})",
        )
    # neck centre; for a gap, the middle of the gap
    q = x[i] + (np.where(a > 0, np.sqrt(r[i] ** 2 - a**2), r[i] + gap / 2))[:, None] * u
    outside = np.linalg.norm(q - np.clip(q, 0.0, L), axis=1)
    keep = outside < b
    # two caps of one sphere must not overlap: their axes at least 2 asin(b/R) apart
    for s in np.unique(np.concatenate([i[keep], j[keep]])):
        own = np.nonzero(keep & ((i == s) | (j == s)))[0]
        if own.size < 2:
            continue
        dirs = np.where((i[own] == s)[:, None], u[own], -u[own])
        cosang = np.clip(dirs @ dirs.T, -1.0, 1.0)
        np.fill_diagonal(cosang, -1.0)
        half = np.arcsin(np.minimum(b[own] / r[s], 1.0))
        if np.any(np.arccos(cosang) < half[:, None] + half[None, :]):
            raise ParameterError(
                "cap_radius_R", res.cap_radius_R, "smaller: two caps of a sphere overlap"
            )
    sel = np.nonzero(keep)[0]
    classes: dict[tuple, int] = {}
    entries, sizing = [], []
    for k in sel:
        r1, r2 = sorted((float(r[i[k]]), float(r[j[k]])))
        base = (round(r1, 9), round(r2, 9), round(float(a[k]), 12), round(float(b[k]), 12))
        if a[k] > 0:
            c = classes.setdefault((*base, 0.0), len(classes))
            entries.append([(c, 1.0)])
            sizing.append(c)
            continue
        pos = np.log(gap[k] / GAP_CLASS_MIN_D) / np.log(GAP_CLASS_RATIO)
        lo = int(np.floor(pos))
        f = pos - lo
        nodes = [GAP_CLASS_MIN_D * GAP_CLASS_RATIO**n for n in (lo, lo + 1)]
        cs = [classes.setdefault((*base, round(w, 12)), len(classes)) for w in nodes]
        entries.append([(cs[0], 1.0 - f), (cs[1], f)])
        sizing.append(cs[0])  # the narrower film sizes the mesh
    return {
        "i": i[sel],
        "j": j[sel],
        "u": u[sel],
        "a": a[sel],
        "gap": gap[sel],
        "b": b[sel],
        "cap_i": x[i[sel]] + np.sqrt(r[i[sel]] ** 2 - b[sel] ** 2)[:, None] * u[sel],
        "cap_j": x[j[sel]] - np.sqrt(r[j[sel]] ** 2 - b[sel] ** 2)[:, None] * u[sel],
        "neck": q[sel],
        "entries": entries,
        "class": np.array(sizing, int),
        "classes": tuple(ContactPair(k[0], k[1], k[2], k[3], gap_D=k[4]) for k in classes),
        "pairs": {(int(i[k]), int(j[k])) for k in sel} | {(int(j[k]), int(i[k])) for k in sel},
    }


#: Subgrid gaps: the widths of the inner problems (their classes), from this one up by this
#: factor; a gap's link conductance is interpolated linearly in log width between two of them.
GAP_CLASS_MIN_D = 1e-3


GAP_CLASS_RATIO = 1.5


def _subgrid_model(
    g: CubeGeometry, caps: dict, glue: bool = True, z_range: tuple[float, float] | None = None
) -> tuple[list[int], set[int], list]:
    """Spheres cut at their caps (the cylinder of radius b between the two caps of each contact
    is taken out: the neck, the film and the caps' lenses), cut by the cube, the cube fragmented
    with them; the cylinders' volumes are removed from the model (not meshed). Returns the
    volumes, the solid ones, and per contact the cap surfaces of each side.

    With ``z_range`` (z0, z1 in D) only the slab of the cube between these heights is built,
    one half of a split cube (:func:`_generate_split`): the spheres and cylinders that reach
    into it, cut by its box; the shapes are the whole cube's there.

    With ``glue`` the cuts at the caps and the fragment use OpenCASCADE's glue option (shift):
    their shapes meet only in coinciding faces and edges (a cap and its cylinder's end, a
    sphere cut by the cube and the cube's face), never cross, which is what the option
    requires. On the 4 D cube of the 330 um paper bed it took the booleans from 51 to 18 s and
    dropped a spurious 2e-6 D edge that the general algorithm left (BENCHMARKS.md);
    :func:`_check_capped` and :func:`_check_fragment` guard it."""
    import gmsh

    occ = gmsh.model.occ
    L = g.edge_D
    z0, z1 = (0.0, L) if z_range is None else z_range
    n = len(caps["i"])
    wanted = np.ones(n, bool)
    spheres = np.ones(len(g.radii_D), bool)
    if z_range is not None:  # what reaches into the slab
        ends = np.stack([caps["cap_i"][:, 2], caps["cap_j"][:, 2]], axis=1)
        reach = _rim_reach(caps)
        wanted = (ends.min(axis=1) - reach < z1) & (ends.max(axis=1) + reach > z0)
        spheres = (g.centres_D[:, 2] - g.radii_D < z1) & (g.centres_D[:, 2] + g.radii_D > z0)
    cyl: dict[int, tuple] = {}
    tools: dict[int, list] = {}
    b_of: dict[int, list[float]] = {}  # the cap radii of each sphere
    for k in np.nonzero(wanted)[0]:
        p0, p1 = caps["cap_i"][k], caps["cap_j"][k]
        cyl[k] = (3, occ.addCylinder(*p0, *(p1 - p0), float(caps["b"][k])))
        for s in (int(caps["i"][k]), int(caps["j"][k])):
            tools.setdefault(s, []).append(cyl[k])
            b_of.setdefault(s, []).append(float(caps["b"][k]))
    pieces = []
    with _glue(glue):
        for s in np.nonzero(spheres)[0]:
            r = float(g.radii_D[s])
            sph = (3, occ.addSphere(*g.centres_D[s], r))
            if s in tools:
                out, _ = occ.cut([sph], tools[s], removeTool=False)
                if glue:
                    _check_capped(out, r, b_of[s])
                pieces += out
            else:
                pieces.append(sph)
    boxes = [(3, occ.addBox(0, 0, z0, L, L, z1 - z0))]
    solid, _ = occ.intersect(pieces, occ.copy(boxes))
    # the holes that reach out of the box cut by it, all in one boolean (one per hole took 7.2
    # instead of 1.3 s on the 4 D cube of the 330 um bed); the rest lie inside
    holes: list[list] = [[] for _ in range(n)]
    lo, hi = np.array([0.0, 0.0, z0]) + 1e-9, np.array([L, L, z1]) - 1e-9
    crossing = []
    for k, c in cyl.items():
        holes[k] = [c]
        ends_k = np.array([caps["cap_i"][k], caps["cap_j"][k]])
        b = float(caps["b"][k])
        if not (np.all(ends_k - b > lo) and np.all(ends_k + b < hi)):
            crossing.append(k)
    if crossing:
        _, inside = occ.intersect([cyl[k] for k in crossing], occ.copy(boxes))
        for k, parts in zip(crossing, inside[: len(crossing)], strict=True):  # then the tool's
            holes[k] = list(parts)
    flat = [h for hs in holes for h in hs]
    volumes = [occ.getMass(3, t) for _, t in solid + flat] if glue else []
    with _glue(glue):
        _, mapping = occ.fragment(boxes, solid + flat)
    occ.synchronize()
    nb = len(boxes)
    if glue:
        _check_fragment(mapping[nb:], volumes, L * L * (z1 - z0))
    ns = len(solid)
    solid_tags = {t for m in mapping[nb : nb + ns] for _, t in m}
    hole_of = {}
    m = nb + ns
    for k, hs in enumerate(holes):
        for _ in hs:
            for _, t in mapping[m]:
                hole_of[t] = k
            m += 1
    cap_surfaces: list[list[list[int]]] = [[[], []] for _ in holes]
    for t, k in hole_of.items():
        for _, srf in gmsh.model.getBoundary([(3, t)], oriented=False):
            up, _ = gmsh.model.getAdjacencies(2, abs(srf))
            if not any(v in solid_tags for v in up):  # the hole's side, in the gas
                continue
            com = np.array(occ.getCenterOfMass(2, abs(srf)))
            u = caps["u"][k]
            side = int(abs((com - caps["cap_j"][k]) @ u) < abs((com - caps["cap_i"][k]) @ u))
            cap_surfaces[k][side].append(abs(srf))
    gmsh.model.removeEntities([(3, t) for t in hole_of])
    # the holes' faces on the cube's faces now bound nothing: not meshed
    loose = [
        (2, t) for _, t in gmsh.model.getEntities(2) if not gmsh.model.getAdjacencies(2, t)[0].size
    ]
    if loose:
        gmsh.model.removeEntities(loose)
    return [t for _, t in gmsh.model.getEntities(3)], solid_tags, cap_surfaces


def _rim_reach(caps: dict) -> np.ndarray:
    """How far (D) each contact's cap rims reach above and below their centres:
    b sqrt(1 - u_z^2) for a rim of radius b about the axis u."""
    return caps["b"] * np.sqrt(np.maximum(0.0, 1.0 - caps["u"][:, 2] ** 2))


@contextmanager
def _glue(on: bool):
    """OpenCASCADE's glue option (shift) for the booleans inside, off again after."""
    import gmsh

    gmsh.option.setNumber("Geometry.OCCBooleanGlue", 1 if on else 0)
    try:
        yield
    finally:
        gmsh.option.setNumber("Geometry.OCCBooleanGlue", 0)


class _GlueFailed(Exception):
    """A glued boolean gave another shape than the general one would."""


def _check_capped(out: list, radius_D: float, cap_radii_D: list[float], rtol=1e-4) -> None:
    """A sphere cut at its caps is one volume bounded by one face per cap and the sphere's
    face, of the sphere's volume less the lens beyond each cap (pi (R - d)^2 (2 R + d) / 3,
    d = sqrt(R^2 - b^2) from the centre; to ``rtol``: OpenCASCADE's volumes of these shapes
    are good to about 1e-5), else :class:`_GlueFailed`. (A glued cut of shapes that cross
    leaves the sphere whole or in pieces.)"""
    import gmsh

    occ = gmsh.model.occ
    R = radius_D
    d = np.sqrt(R**2 - np.asarray(cap_radii_D) ** 2)
    exact = 4 / 3 * np.pi * R**3 - float(np.sum(np.pi * (R - d) ** 2 * (2 * R + d) / 3))
    got = sum(occ.getMass(3, t) for _, t in out)
    faces = sum(len(f) for _, t in out for f in occ.getSurfaceLoops(t)[1])
    if len(out) != 1 or faces != len(cap_radii_D) + 1 or abs(got - exact) > rtol * exact:
        raise _GlueFailed(
            f"a sphere with {len(cap_radii_D)} caps came out as {len(out)} volumes, {faces} "
            f"faces, volume {got:.9g} (expected 1, {len(cap_radii_D) + 1}, {exact:.9g})"
        )


def _check_fragment(mapping: list, volumes: list[float], box_volume: float, rtol=1e-5) -> None:
    """After the cube (or a slab of it, of ``box_volume``) is fragmented with the solids and
    holes, each of these is one volume of its volume before, and the model's volumes fill the
    box once, to ``rtol`` (a 3 D cube's volumes summed to 1.2e-6 below 27 whether glued or
    not); else :class:`_GlueFailed`."""
    import gmsh

    occ = gmsh.model.occ
    for parts, before in zip(mapping, volumes, strict=True):
        got = sum(occ.getMass(3, t) for _, t in parts)
        if len(parts) != 1 or abs(got - before) > rtol * before:
            raise _GlueFailed(f"a piece of {before:.9g} came out as {len(parts)} of {got:.9g}")
    total = sum(occ.getMass(3, t) for _, t in gmsh.model.getEntities(3))
    if abs(total - box_volume) > rtol * box_volume:
        raise _GlueFailed(f"the volumes sum to {total:.9g}, the box is {box_volume:.9g}")


def _extract_caps(caps: dict, cap_surfaces: list, elements: "_Elements", edge_D: float) -> dict:
    """The caps' triangles and the links of the subgrid contacts (see :class:`CubeMesh`)."""
    pts = elements.points
    tris, owner = [], []
    links, cls, weight, neck_weight, shift = [], [], [], [], []
    n_caps = 0
    for k, sides in enumerate(cap_surfaces):
        if not sides[0] or not sides[1]:
            continue  # a cube face between the two caps: no contact in the cube
        ids, area = [], []
        for srfs in sides:
            a = 0.0
            for srf in srfs:
                t = elements.triangles[srf]
                tris.append(t)
                owner.append(np.full(t.shape[1], n_caps))
                e1, e2 = pts[:, t[1]] - pts[:, t[0]], pts[:, t[2]] - pts[:, t[0]]
                a += 0.5 * np.linalg.norm(np.cross(e1, e2, axis=0), axis=0).sum()
            ids.append(n_caps)
            area.append(a)
            n_caps += 1
        # the neck's share in the cube (1 inside, 1/2 on a face, 1/4 on a lattice's edge) over
        # the caps' share: the neck part of the coupling is scaled by it (below, CubeMesh)
        full = np.pi * caps["b"][k] ** 2
        fraction = _disk_fraction(caps["neck"][k], caps["u"][k], caps["a"][k], edge_D)
        for c, w in caps["entries"][k]:
            links.append(ids)
            cls.append(c)
            weight.append(w)
            neck_weight.append(fraction * full / max(float(np.mean(area)), 1e-300))
            shift.append(caps["cap_j"][k] - caps["cap_i"][k])
    return {
        "cap_triangles": np.hstack(tris) if tris else np.zeros((3, 0), np.int64),
        "cap_of_triangle": np.concatenate(owner) if owner else np.zeros(0, np.int64),
        "links": np.array(links, np.int64).reshape(-1, 2),
        "link_class": np.array(cls, np.int64),
        "link_weight": np.array(weight),
        "link_neck_weight": np.array(neck_weight),
        "link_shift": np.array(shift).reshape(-1, 3),
        "contact_classes": caps["classes"],
    }


def _disk_fraction(centre: np.ndarray, axis: np.ndarray, radius: float, edge_D: float) -> float:
    """Fraction of the disk (``centre``, normal ``axis``, ``radius``) inside the cube
    [0, edge]^3, from a polar grid of 40 x 64 points (0 for a gap, whose radius is 0)."""
    if radius <= 0.0:
        return 0.0
    e1 = np.cross(axis, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.5:
        e1 = np.cross(axis, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    rho = radius * np.sqrt((np.arange(40) + 0.5) / 40)  # equal-area rings
    phi = 2 * np.pi * (np.arange(64) + 0.5) / 64
    x = (
        centre[None, None, :]
        + (rho[:, None, None] * np.cos(phi)[None, :, None]) * e1
        + (rho[:, None, None] * np.sin(phi)[None, :, None]) * e2
    ).reshape(-1, 3)
    tol = 1e-9 * max(edge_D, 1.0)
    return float(np.mean(np.all((x > -tol) & (x < edge_D + tol), axis=1)))


def _neck_axes(g: CubeGeometry, cp: np.ndarray) -> np.ndarray:
    """Unit axes of the necks at ``cp``: a neck's centre lies on the line between the centres of
    its two spheres, so the direction from the nearer centre is its axis."""
    from scipy.spatial import cKDTree

    centres, _ = g.pore_spheres()
    _, k = cKDTree(centres).query(cp)
    v = cp - centres[k]
    return v / np.linalg.norm(v, axis=1)[:, None]


def _cap_sizes(sf: SizeField, caps: dict, res: "MeshResolution") -> None:
    """Sizes of the subgrid caps, at a distance d from a cap's rim (the circle of radius b about
    its centre, on either sphere): ``cap_rim_factor`` x b, graded; ``cap_film_factor`` x the width
    of the gas film that starts at the rim, h = h0 + ((b + d)^2 - a^2) / (2 R*), with the class
    that sizes the cap, in ``cap_film_region``; and ``cap_size_factor`` x b within b of the rim
    (the whole cap is), in ``cap_size_region``."""
    for c, pair in enumerate(caps["classes"]):
        sel = np.nonzero(caps["class"] == c)[0]
        if not sel.size:
            continue
        b, a, h0 = pair.cap_radius_D, pair.neck_radius_D, pair.gap_D
        rstar = pair.radius_1_D * pair.radius_2_D / (pair.radius_1_D + pair.radius_2_D)
        centres = np.vstack([caps["cap_i"][sel], caps["cap_j"][sel]])
        axes = np.vstack([caps["u"][sel], caps["u"][sel]])
        sf.threshold(centres, res.cap_rim_factor * b, 0.0, res.grading, axes, b)
        sf.film(centres, res.cap_film_factor, (h0, a, b, rstar), axes, b, res.cap_film_region)
        if res.cap_size_factor < 1.0:
            size = res.cap_size_factor * b
            sf.threshold(centres, size, b, res.grading, axes, b, res.cap_size_region)
