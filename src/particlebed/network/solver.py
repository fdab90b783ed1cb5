"""Graph of the bed and its Kirchhoff solve: pairs, cut-off radii, Laplacian, isothermal plates.

Vectorised numpy / scipy (a k-d tree for the neighbours, no Python loop over pairs) and one
compiled (numba) loop for the Voronoi faces, in blocks over numba's threads:

- :func:`find_pairs`: every pair whose surface gap is below ``max_gap_m`` (cKDTree).
- :func:`face_polygons`: each pair's face of the radical (power) Voronoi tessellation, exactly:
  the polygon of the pair's radical plane that the radical planes of the two spheres' other
  neighbours leave (half-plane clipping), its area, its part within the smaller radius of the
  axis (the near-contact film's reach) and, on request, its angle on the circles of the
  film's quadrature radii (the radial tubes' weights). A face that does not contain the axis
  point (an off-axis neighbour) has no near-contact film; its gas is in the tubes and the
  matrix.
- :func:`laplacian` and :func:`solve_plates`: the weighted graph Laplacian, nodes of the two
  plates held at 0 and 1, the rest solved by conjugate gradients preconditioned by pyamg's
  smoothed aggregation, with the inner products and the coarsest level's solve of
  ``particlebed.numerics`` (a fixed order of operations: the same numbers on every CPU), each
  condition with the hierarchy of its own matrix (the same numbers whatever was solved before);
  ``method="direct"`` (scipy's SuperLU, whose BLAS kernels follow the CPU) on request. Parts of
  the graph joined to neither plate or to one only carry no heat and are left out (one-plate
  parts take that plate's temperature).
"""

import time
from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from scipy import sparse
from scipy.spatial import cKDTree

#: Relative residual of AMG-preconditioned CG (the flux balance is then ~1e-9).
CG_RTOL = 1e-11


def find_pairs(
    positions_m: np.ndarray, radii_m: np.ndarray, max_gap_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs (i < j) whose surface gap |x_j - x_i| - R_i - R_j is below ``max_gap_m``, m:
    returns (i, j, gap_m) with int32 indices; overlaps give negative gaps."""
    x = np.asarray(positions_m, float)
    r = np.asarray(radii_m, float)
    tree = cKDTree(x)
    pairs = tree.query_pairs(2.0 * float(r.max()) + max_gap_m, output_type="ndarray")
    if pairs.size == 0:
        empty = np.zeros(0, np.int32)
        return empty, empty, np.zeros(0)
    i = pairs[:, 0].astype(np.int32)
    j = pairs[:, 1].astype(np.int32)
    del pairs
    gap = np.linalg.norm(x[j] - x[i], axis=1) - r[i] - r[j]
    keep = gap < max_gap_m
    return i[keep], j[keep], gap[keep]


@dataclass(frozen=True)
class FacePolygons:
    """The pairs' radical (power) Voronoi faces, exactly (SI units, one entry per pair):
    ``area_m2``, the face's area; ``disk_area_m2``, the area of its part within
    ``clip_radius_m`` of the pair axis (the film's reach); ``surrounds_axis``: the face
    contains the axis point (False for off-axis neighbours, whose face lies beside the axis;
    an empty face has area 0). With film nodes (:func:`face_polygons`'s ``nodes``):
    ``outer_radius_m``, the face's farthest vertex from the axis, and the fraction of the
    circle of radius r about the axis that lies in the face, Theta(r) / 2 pi, at the film's
    nodes on [a, r_c] (``cover_inner``) and on [r_c, outer radius] (``cover_outer``), float32,
    pairs x nodes each, one row per pair of ``faces_of`` (in its order)."""

    area_m2: np.ndarray
    disk_area_m2: np.ndarray
    surrounds_axis: np.ndarray
    outer_radius_m: np.ndarray | None = None
    cover_inner: np.ndarray | None = None
    cover_outer: np.ndarray | None = None


def face_polygons(
    positions_m: np.ndarray,
    radii_m: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    *,
    cap_m: np.ndarray,
    clip_radius_m: np.ndarray,
    box_lo_m: np.ndarray,
    box_hi_m: np.ndarray,
    faces_of: np.ndarray | None = None,
    nodes: tuple | None = None,
) -> FacePolygons:
    """The exact radical Voronoi faces of the pairs (i, j), as polygons in their planes.

    The face of (i, j) lies on the radical plane, s_ij = (d_ij^2 + R_i^2 - R_j^2) / (2 d_ij)
    from x_i along the pair axis. Every other neighbour k of i (or of j) keeps the half of
    it nearer to i in power, (y - x_i) . u_ik <= s_ik: a half-plane of the face plane. The
    face is the polygon that all of them leave, clipped (Sutherland-Hodgman, float64) from
    the regular 12-gon circumscribing the circle of radius ``cap_m`` about the axis (a face
    open on a side of the bed would otherwise run out along its open edges) and by the box
    ``box_lo_m`` .. ``box_hi_m`` (m, 3 each: the bed's walls, its free surface, the outer
    faces of a lattice block). Exact for every face whose bounding neighbours are in the pair
    list and whose vertices lie within ``cap_m``; tests/test_network.py checks it against the
    power diagram from qhull (the lower convex hull of the lifted points (x, |x|^2 - R^2)).

    ``disk_area_m2`` is the polygon's intersection with the disk of radius ``clip_radius_m``
    about the axis, exactly (per edge, the triangle from the axis point cut by the circle).
    The neighbours k are those of the pair list itself (every sphere's pairs, in a CSR
    adjacency); ``faces_of`` (pair indices, default all) selects the pairs whose faces are
    computed (the others only bound them; their entries stay 0). The loop over pairs and
    their neighbours is compiled (:func:`_face_kernel`, numba, in blocks over its threads:
    the same faces on any number of threads).

    ``nodes`` = (neck radius a per pair, m; cut-off: 0 for the face's equal-area radius r_c of
    its part within ``clip_radius_m``, else that fraction of ``clip_radius_m``; fractions t of
    the inner nodes, r = a + (r_c - a) t; fractions of the outer nodes, r = r_c + (r_out -
    r_c) t) asks for the face's coverage at the film's nodes as well (:class:`FacePolygons`):
    the arcs of the circle that the polygon's edges cut off, merged."""
    x = np.ascontiguousarray(positions_m, dtype=float)
    r = np.ascontiguousarray(radii_m, dtype=float)
    i = np.ascontiguousarray(i, dtype=np.int64)
    j = np.ascontiguousarray(j, dtype=np.int64)
    n_pairs = i.size
    area = np.zeros(n_pairs)
    disk = np.zeros(n_pairs)
    around = np.zeros(n_pairs, dtype=np.bool_)
    if n_pairs == 0:
        return FacePolygons(area, disk, around)
    cap = np.ascontiguousarray(np.broadcast_to(cap_m, (n_pairs,)), dtype=float)
    clip = np.ascontiguousarray(np.broadcast_to(clip_radius_m, (n_pairs,)), dtype=float)
    box = np.ascontiguousarray(np.stack([box_lo_m, box_hi_m]), dtype=float)
    # directed edges (i -> j, then j -> i) grouped by their source: CSR adjacency (the
    # neighbours' directions and planes are computed in the kernel: no per-edge arrays)
    src = np.concatenate([i, j])
    nbr = np.concatenate([j, i])[np.argsort(src, kind="stable")].astype(np.int32)
    start = np.zeros(x.shape[0] + 1, np.int64)
    np.cumsum(np.bincount(src, minlength=x.shape[0]), out=start[1:])
    del src
    which = np.arange(n_pairs) if faces_of is None else np.asarray(faces_of, np.int64)
    if nodes is None:
        neck, cut, t_in, t_out = np.zeros(n_pairs), 0.0, np.zeros(0), np.zeros(0)
    else:
        neck, cut, t_in, t_out = nodes
        neck = np.ascontiguousarray(np.broadcast_to(neck, (n_pairs,)), dtype=float)
        t_in = np.ascontiguousarray(t_in, dtype=float)
        t_out = np.ascontiguousarray(t_out, dtype=float)
    # the film's coverage: one row per pair of ``which``
    r_out = np.zeros(which.size)
    c_in = np.zeros((which.size, t_in.size), np.float32)
    c_out = np.zeros((which.size, t_out.size), np.float32)
    _face_kernel(
        x, r, i, j, which, cap, clip, box, start, nbr, area, disk, around,
        neck, float(cut), t_in, t_out, r_out, c_in, c_out,
    )  # fmt: skip
    if nodes is None:
        return FacePolygons(area, disk, around)
    return FacePolygons(area, disk, around, r_out, c_in, c_out)


#: Sides of the polygon a face is clipped from (:func:`face_polygons`); at most this many
#: plus one per clipping half-plane are kept.
_START_SIDES = 12
_MAX_VERTICES = 128


@njit(cache=True, error_model="numpy", nogil=True)
def _clip_half_plane(px, py, n, ca, cb, cc, qx, qy):  # noqa: PLR0913
    """Sutherland-Hodgman: the polygon (px, py)[:n] clipped to ca x + cb y <= cc, written to
    (qx, qy); returns its vertex count."""
    m = 0
    if n == 0:
        return 0
    prev = n - 1
    dp = ca * px[prev] + cb * py[prev] - cc
    for k in range(n):
        dk = ca * px[k] + cb * py[k] - cc
        if (dk <= 0.0) != (dp <= 0.0):
            t = dp / (dp - dk)
            if m < qx.size:
                qx[m] = px[prev] + t * (px[k] - px[prev])
                qy[m] = py[prev] + t * (py[k] - py[prev])
                m += 1
        if dk <= 0.0 and m < qx.size:
            qx[m] = px[k]
            qy[m] = py[k]
            m += 1
        prev = k
        dp = dk
    return m


@njit(cache=True, error_model="numpy", nogil=True)
def _triangle_in_disk(ax, ay, bx, by, rad):
    """Signed area of the triangle (0, a, b) inside the disk of radius ``rad`` about 0."""
    r2 = rad * rad
    dx, dy = bx - ax, by - ay
    aa = dx * dx + dy * dy
    if aa == 0.0:
        return 0.0
    bb = ax * dx + ay * dy
    cc = ax * ax + ay * ay - r2
    disc = bb * bb - aa * cc
    # the segment's pieces: [0, t1], [t1, t2], [t2, 1] with the chord inside the circle
    t1, t2 = 1.0, 1.0
    if disc > 0.0:
        sq = np.sqrt(disc)
        t1 = min(max((-bb - sq) / aa, 0.0), 1.0)
        t2 = min(max((-bb + sq) / aa, 0.0), 1.0)
    else:
        t1, t2 = 0.0, 0.0
    total = 0.0
    ts = (0.0, t1, t2, 1.0)
    for k in range(3):
        s0, s1 = ts[k], ts[k + 1]
        if s1 <= s0:
            continue
        ux, uy = ax + s0 * dx, ay + s0 * dy
        vx, vy = ax + s1 * dx, ay + s1 * dy
        cross = ux * vy - uy * vx
        if k == 1 and disc > 0.0:  # the chord, inside the circle: the straight triangle
            total += 0.5 * cross
        else:  # outside the circle: the circular sector
            total += 0.5 * r2 * np.arctan2(cross, ux * vx + uy * vy)
    return total


@njit(cache=True, error_model="numpy", nogil=True)
def _edge_sectors(px, py, n, h, c, s0, span, sign):
    """Per edge of the polygon (px, py)[:n]: the distance h of its line from 0 and the angle c
    of the line's foot, and the angular sector that the triangle (0, P, Q) spans (start s0,
    width span, sign +1 counter-clockwise): the polygon is the signed sum of these triangles.
    Returns the smallest h over the edges (the inradius about 0 when 0 is inside)."""
    low = np.inf
    for k in range(n):
        q = (k + 1) % n
        ax_, ay_, bx_, by_ = px[k], py[k], px[q], py[q]
        ex, ey = bx_ - ax_, by_ - ay_
        length = np.sqrt(ex * ex + ey * ey)
        delta = np.arctan2(ax_ * by_ - ay_ * bx_, ax_ * bx_ + ay_ * by_)
        if length == 0.0 or delta == 0.0:
            span[k] = 0.0
            continue
        nx, ny = ey / length, -ex / length
        hk = nx * ax_ + ny * ay_
        if hk < 0.0:
            nx, ny, hk = -nx, -ny, -hk
        h[k] = hk
        c[k] = np.arctan2(ny, nx)
        start = np.arctan2(ay_, ax_)
        sign[k] = 1.0 if delta > 0.0 else -1.0
        span[k] = abs(delta)
        s0[k] = start if delta > 0.0 else start + delta
        low = min(low, hk)
    return low


@njit(cache=True, error_model="numpy", nogil=True)
def _circle_cover(n, rad, h, c, s0, span, sign):
    """Fraction of the circle of radius ``rad`` about 0 inside the polygon of
    :func:`_edge_sectors`: in each triangle's sector the circle is inside where
    cos(phi - c) <= h / rad, i.e. outside the arc |phi - c| < arccos(h / rad); signed sum."""
    two_pi = 2.0 * np.pi
    total = 0.0
    for k in range(n):
        if span[k] == 0.0:
            continue
        inside = span[k]
        if h[k] < rad:
            w = np.arccos(h[k] / rad)
            cc = c[k] + two_pi * np.floor((s0[k] + 0.5 * span[k] - c[k]) / two_pi + 0.5)
            cut = min(s0[k] + span[k], cc + w) - max(s0[k], cc - w)
            if cut > 0.0:
                inside -= cut
        total += sign[k] * inside
    return min(max(total / two_pi, 0.0), 1.0)


#: Rows per block of the face kernel's parallel loop (each block has its own buffers; a pair's
#: face does not depend on the block or thread that computes it).
_FACE_BLOCK = 4096


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def _face_kernel(  # noqa: PLR0913
    x, r, pi, pj, which, cap, clip, box, start, nbr, area, disk, around,
    neck, cut, t_in, t_out, r_out, c_in, c_out,
):  # fmt: skip
    """Fill ``area``, ``disk``, ``around`` (and the coverage) for :func:`face_polygons`, the
    rows in blocks over numba's threads (:func:`_face_rows`)."""
    n_blocks = (which.size + _FACE_BLOCK - 1) // _FACE_BLOCK
    for k in prange(n_blocks):
        _face_rows(
            k * _FACE_BLOCK, min((k + 1) * _FACE_BLOCK, which.size),
            x, r, pi, pj, which, cap, clip, box, start, nbr, area, disk, around,
            neck, cut, t_in, t_out, r_out, c_in, c_out,
        )  # fmt: skip


@njit(cache=True, error_model="numpy", nogil=True)
def _face_rows(  # noqa: PLR0913
    lo, hi, x, r, pi, pj, which, cap, clip, box, start, nbr, area, disk, around,
    neck, cut, t_in, t_out, r_out, c_in, c_out,
):  # fmt: skip
    """The rows lo:hi of :func:`_face_kernel`: per pair its in-plane frame, the starting
    polygon, then the half-planes of both spheres' other neighbours (i's first, then j's) and
    of the box."""
    px = np.empty(_MAX_VERTICES)
    py = np.empty(_MAX_VERTICES)
    qx = np.empty(_MAX_VERTICES)
    qy = np.empty(_MAX_VERTICES)
    eh = np.empty(_MAX_VERTICES)
    ec = np.empty(_MAX_VERTICES)
    es0 = np.empty(_MAX_VERTICES)
    espan = np.empty(_MAX_VERTICES)
    esign = np.empty(_MAX_VERTICES)
    ue = np.empty(3)
    pv = np.empty(3)
    qv = np.empty(3)
    n0 = _START_SIDES
    for row in range(lo, hi):
        p = which[row]
        a, b = pi[p], pj[p]
        dx = x[b, 0] - x[a, 0]
        dy = x[b, 1] - x[a, 1]
        dz = x[b, 2] - x[a, 2]
        dist = np.sqrt(dx * dx + dy * dy + dz * dz)
        ax, ay, az = dx / dist, dy / dist, dz / dist
        # frame (p, q) of the face plane: p = axis x helper, q = axis x p
        if abs(ax) < 0.9:
            hx, hy, hz = 1.0, 0.0, 0.0
        else:
            hx, hy, hz = 0.0, 1.0, 0.0
        pv[0] = ay * hz - az * hy
        pv[1] = az * hx - ax * hz
        pv[2] = ax * hy - ay * hx
        norm = np.sqrt(pv[0] ** 2 + pv[1] ** 2 + pv[2] ** 2)
        pv /= norm
        qv[0] = ay * pv[2] - az * pv[1]
        qv[1] = az * pv[0] - ax * pv[2]
        qv[2] = ax * pv[1] - ay * pv[0]
        s_ab = (dist * dist + r[a] ** 2 - r[b] ** 2) / (2.0 * dist)
        # the starting polygon: the regular n0-gon whose sides touch the circle of radius cap
        reach = cap[p] / np.cos(np.pi / n0)
        for m in range(n0):
            phi = 2.0 * np.pi * (m + 0.5) / n0
            px[m] = reach * np.cos(phi)
            py[m] = reach * np.sin(phi)
        n = n0
        far = reach
        inside = True
        for side in range(2):
            if side == 0:
                src, other, s_e, sign = a, b, s_ab, 1.0
            else:
                src, other, s_e, sign = b, a, dist - s_ab, -1.0
            ue[0], ue[1], ue[2] = sign * ax, sign * ay, sign * az
            for f in range(start[src], start[src + 1]):
                k = nbr[f]
                if k == other or n == 0:
                    continue
                vx = x[k, 0] - x[src, 0]
                vy = x[k, 1] - x[src, 1]
                vz = x[k, 2] - x[src, 2]
                dk = np.sqrt(vx * vx + vy * vy + vz * vz)
                if dk == 0.0:  # a sphere on top of another: no plane between them
                    continue
                vx, vy, vz = vx / dk, vy / dk, vz / dk
                plane_f = (dk * dk + r[src] ** 2 - r[k] ** 2) / (2.0 * dk)
                cos = ue[0] * vx + ue[1] * vy + ue[2] * vz
                ca = vx * pv[0] + vy * pv[1] + vz * pv[2]
                cb = vx * qv[0] + vy * qv[1] + vz * qv[2]
                cc = plane_f - cos * s_e
                if cc <= 1e-9 * abs(s_e):
                    inside = False  # the axis point is not in this sphere's part
                if cc >= np.sqrt(ca * ca + cb * cb) * far:
                    continue  # the line lies beyond the polygon's farthest vertex
                n = _clip_half_plane(px, py, n, ca, cb, cc, qx, qy)
                px, qx = qx, px
                py, qy = qy, py
                far = 0.0
                for m in range(n):
                    far = max(far, px[m] * px[m] + py[m] * py[m])
                far = np.sqrt(far)
        # the box: x0 + alpha p + beta q within lo .. hi along each axis
        for c in range(3):
            x0 = x[a, c] + s_ab * (dx, dy, dz)[c] / dist
            for hi in range(2):
                sgn = 1.0 if hi else -1.0
                cc = sgn * (box[hi, c] - x0)
                ca, cb = sgn * pv[c], sgn * qv[c]
                if n == 0 or cc >= np.sqrt(ca * ca + cb * cb) * far:
                    continue
                if cc <= 0.0:
                    inside = False
                n = _clip_half_plane(px, py, n, ca, cb, cc, qx, qy)
                px, qx = qx, px
                py, qy = qy, py
        tot = 0.0
        dsk = 0.0
        for m in range(n):
            k = (m + 1) % n
            tot += 0.5 * (px[m] * py[k] - px[k] * py[m])
            dsk += _triangle_in_disk(px[m], py[m], px[k], py[k], clip[p])
        area[p] = max(tot, 0.0)
        disk[p] = min(max(dsk, 0.0), area[p])
        around[p] = inside and n > 0
        if t_in.size + t_out.size == 0 or area[p] <= 0.0:
            continue
        far = 0.0
        for m in range(n):
            far = max(far, np.sqrt(px[m] * px[m] + py[m] * py[m]))
        r_out[row] = far
        if not around[p]:
            rc = 0.0
        elif cut > 0.0:
            rc = cut * clip[p]
        else:
            rc = np.sqrt(disk[p] / np.pi)
        inradius = _edge_sectors(px, py, n, eh, ec, es0, espan, esign)
        if not around[p]:
            inradius = 0.0
        a0 = min(neck[p], rc)
        for m in range(t_in.size):
            rad = a0 + (rc - a0) * t_in[m]
            inner = rad <= inradius
            c_in[row, m] = 1.0 if inner else _circle_cover(n, rad, eh, ec, es0, espan, esign)
        for m in range(t_out.size):
            rad = rc + max(far - rc, 0.0) * t_out[m]
            inner = rad <= inradius
            c_out[row, m] = 1.0 if inner else _circle_cover(n, rad, eh, ec, es0, espan, esign)


def laplacian(n_nodes: int, i: np.ndarray, j: np.ndarray, h: np.ndarray) -> sparse.csr_matrix:
    """Weighted graph Laplacian (n x n, CSR): L_ii = sum of the conductances at i, L_ij = -H."""
    rows = np.concatenate([i, j, i, j])
    cols = np.concatenate([j, i, i, j])
    data = np.concatenate([-h, -h, h, h])
    return sparse.csr_matrix((data, (rows, cols)), shape=(n_nodes, n_nodes))


@dataclass(frozen=True)
class PlateSolution:
    """Node temperatures for plates at 0 (``low``) and 1 (``high``) (NaN: no conducting path
    to either plate), the heat flows out of the hot and into the cold plate (W per K), the
    solver used, CG iterations and seconds."""

    temperature: np.ndarray
    heat_in_W_K: float
    heat_out_W_K: float
    method: str
    iterations: int
    solve_time_s: float

    @property
    def flux_imbalance(self) -> float:
        """|Q_in - Q_out| / Q_in (0 when nothing flows)."""
        if self.heat_in_W_K == 0.0:
            return 0.0
        return abs(self.heat_in_W_K - self.heat_out_W_K) / abs(self.heat_in_W_K)


def _reduced_system(
    n_nodes: int, i: np.ndarray, j: np.ndarray, h: np.ndarray, low: np.ndarray, high: np.ndarray
) -> dict:
    """The free unknowns of :func:`solve_plates`: the parts of the graph (pairs with H > 0)
    that join both plates, their matrix ``a`` and right-hand side ``b`` (high plate at 1), the
    live pairs and the temperatures known without a solve (plates, one-plate parts; NaN
    elsewhere)."""
    from scipy.sparse.csgraph import connected_components

    live = h > 0
    li, lj, lh = i[live], j[live], h[live]
    adj = sparse.coo_matrix((np.ones(li.size), (li, lj)), shape=(n_nodes, n_nodes))
    _, label = connected_components(adj, directed=False)
    is_low = np.zeros(n_nodes, bool)
    is_low[low] = True
    is_high = np.zeros(n_nodes, bool)
    is_high[high] = True
    both = np.intersect1d(label[is_low], label[is_high])
    active = np.isin(label, both)
    temp = np.full(n_nodes, np.nan)
    temp[np.isin(label, np.unique(label[is_low]))] = 0.0
    temp[np.isin(label, np.unique(label[is_high]))] = 1.0
    temp[is_low] = 0.0
    temp[is_high] = 1.0
    free = active & ~is_low & ~is_high
    sys = dict(li=li, lj=lj, lh=lh, is_low=is_low, is_high=is_high, temp=temp, joined=both.size > 0)
    sys["idx"] = np.flatnonzero(free)
    if both.size and sys["idx"].size:
        lap = laplacian(n_nodes, li, lj, lh)
        idx = sys["idx"]
        sys["a"] = lap[idx][:, idx].tocsr()
        sys["b"] = -(lap[idx][:, np.flatnonzero(is_high)] @ np.ones(int(is_high.sum())))
    return sys


def _method(method, n_free: int) -> str:
    """The method of ``"auto"`` is ``"amg"``, the portable solve, at every size (SuperLU,
    ``"direct"``, was faster up to about 15k unknowns on a poured bed, but rounds by the CPU's
    BLAS kernels); a strategy object (``particlebed.numerics.solvers.LinearSolver``) is
    called by its name."""
    if not isinstance(method, str):
        return str(method.name)
    return "amg" if method == "auto" else method


def prepare_hierarchy(
    n_nodes: int,
    i: np.ndarray,
    j: np.ndarray,
    h: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    method: str = "auto",
    cache: dict | None = None,
) -> bool:
    """Build the AMG hierarchy of the system :func:`solve_plates` would solve with these
    conductances into ``cache`` (for the later conditions of the same graph and direction),
    when that system goes to AMG; returns whether it built one."""
    if cache is None:
        return False
    sys = _reduced_system(n_nodes, i, j, h, low, high)
    if "a" not in sys or _method(method, sys["idx"].size) != "amg":
        return False
    _hierarchy(_jacobi_scaled(sys["a"])[0], cache)
    return True


def solve_plates(
    n_nodes: int,
    i: np.ndarray,
    j: np.ndarray,
    h: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    method: str = "auto",
    cache: dict | None = None,
) -> PlateSolution:
    """Kirchhoff's laws on the graph with the ``low`` nodes at 0 and the ``high`` nodes at 1.

    ``method``: ``"direct"`` (SuperLU), ``"amg"`` or ``"auto"`` (= amg, the portable one), or a
    linear solver strategy (``particlebed.numerics.solvers.LinearSolver``, e.g.
    ``DirectCholesky()``), called as ``method.solve(A, b, 0, CG_RTOL, hints)``.
    Only the parts of the graph (over pairs with H > 0) that join both plates are solved; the
    others carry no heat (NaN temperature, or the plate's where they touch one). ``cache``: a
    dict kept by the caller per graph and direction, holding the hierarchy that
    :func:`prepare_hierarchy` built for a matrix (:func:`_amg_solve` uses it for that matrix
    only)."""
    t0 = time.perf_counter()
    sys = _reduced_system(n_nodes, i, j, h, low, high)
    li, lj, lh, temp = sys["li"], sys["lj"], sys["lh"], sys["temp"]
    is_low, is_high = sys["is_low"], sys["is_high"]
    iterations = 0
    used = "none"
    if "a" in sys:
        idx = sys["idx"]
        used = _method(method, idx.size)
        if not isinstance(method, str):  # a strategy (particlebed.numerics.solvers)
            from particlebed.numerics.solvers import SolveHints

            b = sys["b"]
            temp[idx], iterations = method.solve(
                sys["a"], b, np.zeros_like(b), CG_RTOL, SolveHints("network")
            )
        elif used == "direct":
            from scipy.sparse.linalg import splu

            # symmetric mode with a minimum-degree ordering of A + A^T: 2x faster than
            # spsolve's default (COLAMD) on these graphs
            lu = splu(
                sys["a"].tocsc(),
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
            temp[idx] = lu.solve(sys["b"])
        else:
            temp[idx], iterations = _amg_solve(sys["a"], sys["b"], cache)
    elif sys["joined"]:
        used = "direct"
    # heat out of the hot plate and into the cold one over the pairs that cross them
    dt = np.nan_to_num(temp[lj] - temp[li])
    q = lh * dt  # flow j -> i ... sign: positive when T_j > T_i, heat flows from j to i
    heat_in = float(q[is_high[lj] & ~is_high[li]].sum() - q[is_high[li] & ~is_high[lj]].sum())
    heat_out = float(q[is_low[li] & ~is_low[lj]].sum() - q[is_low[lj] & ~is_low[li]].sum())
    return PlateSolution(temp, heat_in, heat_out, used, iterations, time.perf_counter() - t0)


def _jacobi_scaled(a: sparse.csr_matrix) -> tuple[sparse.csr_matrix, np.ndarray]:
    """D^-1/2 A D^-1/2 and D^-1/2 (the hierarchy stays well conditioned when conductances
    span decades)."""
    dinv = 1.0 / np.sqrt(a.diagonal())
    scale = sparse.diags(dinv)
    return (scale @ a @ scale).tocsr(), dinv


def _matrix_digest(s: sparse.csr_matrix) -> bytes:
    import hashlib

    h = hashlib.blake2b(digest_size=16)
    for a in (s.indptr, s.indices, s.data):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.digest()


def _hierarchy(s: sparse.csr_matrix, cache: dict | None, digest: bytes | None = None):
    """Smoothed-aggregation hierarchy of ``s`` whose coarsest level is solved by a Cholesky
    factor in a fixed order (``particlebed.numerics``; pyamg's LAPACK pseudo-inverse rounds by
    the CPU), stored in ``cache`` with the digest of ``s`` (``digest``, if the caller has it)."""
    import pyamg

    from particlebed.numerics import cholesky_solve, small_cholesky

    # local (Gershgorin) weighting of the prolongation smoother: no spectral-radius
    # estimate, 3x cheaper set-up for the same iterations on these graphs
    ml = pyamg.smoothed_aggregation_solver(
        s, symmetry="hermitian", max_coarse=500, smooth=("jacobi", {"weighting": "local"})
    )
    factor = small_cholesky(ml.levels[-1].A)
    if factor is not None:
        ml.coarse_solver = lambda _a, b: cholesky_solve(factor, np.ravel(b))
    if cache is not None:
        cache.update(digest=_matrix_digest(s) if digest is None else digest, ml=ml)
    return ml


def _amg_solve(
    a: sparse.csr_matrix, b: np.ndarray, cache: dict | None = None
) -> tuple[np.ndarray, int]:
    """CG (``particlebed.numerics``) preconditioned by pyamg smoothed aggregation (symmetric
    positive definite system), from zero, to the relative residual :data:`CG_RTOL`.

    With ``cache`` (a dict kept by the caller for one graph and direction), a hierarchy that
    :func:`prepare_hierarchy` built from this very matrix is used instead of a new one; any
    other matrix (another condition) gets its own, so that no solve depends on the ones
    before it."""
    from particlebed.numerics import conjugate_gradients

    s, dinv = _jacobi_scaled(a)
    ml = digest = None
    if cache is not None:
        digest = _matrix_digest(s)
        if cache.get("digest") == digest:
            ml = cache.get("ml")
    if ml is None:
        ml = _hierarchy(s, cache, digest)
    M = ml.aspreconditioner()
    count = [0]

    def step(_x):
        count[0] += 1

    y, info = conjugate_gradients(
        s.dot, b * dinv, np.zeros_like(b), M.matvec, rtol=CG_RTOL, maxiter=500, callback=step
    )
    return y * dinv, count[0]
