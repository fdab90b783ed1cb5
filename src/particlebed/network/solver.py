"""Graph of the bed and its Kirchhoff solve: pairs, cut-off radii, Laplacian, isothermal plates.

Vectorised numpy / scipy (a k-d tree for the neighbours, no Python loop over pairs) and one
compiled (numba) loop for the Voronoi faces:

- :func:`find_pairs`: every pair whose surface gap is below ``max_gap_m`` (cKDTree).
- :func:`face_radii`: where each pair's gas film ends, r_c: the inscribed radius of the pair's
  face in the radical (power) Voronoi tessellation, seen from the pair axis, at most the smaller
  radius (beyond R the lines parallel to the axis no longer meet both spheres). For neighbours
  k of sphere i, the face of (i, j) lies on the radical plane at s_ij = (d_ij^2 + R_i^2 -
  R_j^2) / (2 d_ij) from x_i, and the plane of (i, k) cuts it at the distance
  t_k = (s_ik - cos(theta) s_ij) / sin(theta) from the axis (theta: angle between the two
  pair directions); r_face = min over k of t_k, over the neighbours of both spheres. For equal
  spheres at equal distances t = (d/2) tan(theta/2): R for the simple-cubic lattice
  (theta = 90 deg). A pair whose face is empty (t < 0: not a Voronoi neighbour) carries no gas.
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
from numba import njit
from scipy import sparse
from scipy.spatial import cKDTree

#: Relative residual of AMG-preconditioned CG (the flux balance is then ~1e-9).
CG_RTOL = 1e-11
#: Directions in which each pair's Voronoi face is sampled (:func:`face_radii`).
FACE_ANGLES = 16
#: Turn of the sampling directions, in steps: a square face seen in a frame along the
#: lattice axes is sampled exactly (root of the polar-sum error at 16 directions).
FACE_TURN = 0.2091444546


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


def face_radii(
    positions_m: np.ndarray,
    radii_m: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    n_angles: int = FACE_ANGLES,
    cap_m: np.ndarray | None = None,
) -> np.ndarray:
    """The pairs' radical Voronoi faces in polar form around the pair axis: for each pair and
    each of ``n_angles`` directions in the face plane, the distance from the axis to the face's
    edge, m (pairs x n_angles; ``inf`` where no neighbour bounds it, 0 where the face is empty).

    The face of (i, j) lies on the radical plane, s_ij = (d_ij^2 + R_i^2 - R_j^2) / (2 d_ij)
    from x_i; the plane of another neighbour k of i cuts it on the line at t_k = (s_ik -
    cos(theta) s_ij) / sin(theta) from the axis, in the in-plane direction of k (theta: angle
    between the pair directions), so the edge in direction phi is at min_k t_k / cos(phi -
    phi_k) over the k with cos(phi - phi_k) > 0. Neighbours of j bound the same face from
    the other side; the pair takes the smaller of the two. A face that does not surround the
    axis point (some t_k <= 0) is taken as empty. ``cap_m`` (per pair): planes farther than
    this are skipped (they cannot bound a face that is clipped there anyway). Sampled at
    :data:`FACE_ANGLES` directions, turned by :data:`FACE_TURN`, a face's area (pi times the mean of
    rho^2) is within -2.4..+4.9 % for a square (any rotation), unbiased on average.

    The neighbours k are those of the pair list itself (every sphere's pairs, in a CSR
    adjacency); the loop over pairs and their neighbours is compiled (:func:`_face_kernel`,
    numba, one thread), float64 throughout."""
    x = np.ascontiguousarray(positions_m, dtype=float)
    r = np.ascontiguousarray(radii_m, dtype=float)
    i = np.ascontiguousarray(i, dtype=np.int64)
    j = np.ascontiguousarray(j, dtype=np.int64)
    n_pairs = i.size
    if n_pairs == 0:
        return np.zeros((0, n_angles))
    cap = (
        np.full(n_pairs, np.inf)
        if cap_m is None
        else np.ascontiguousarray(np.broadcast_to(cap_m, (n_pairs,)), dtype=float)
    )
    # directed edges (i -> j, then j -> i) grouped by their source: CSR adjacency
    src = np.concatenate([i, j])
    dst = np.concatenate([j, i])
    order = np.argsort(src, kind="stable")
    nbr = dst[order]
    start = np.zeros(x.shape[0] + 1, np.int64)
    np.cumsum(np.bincount(src, minlength=x.shape[0]), out=start[1:])
    # each edge's unit vector and radical-plane distance, in CSR order
    vec = x[nbr] - x[src[order]]
    d = np.sqrt(np.einsum("ij,ij->i", vec, vec))
    unit = vec / d[:, None]
    plane = (d**2 + r[src[order]] ** 2 - r[nbr] ** 2) / (2.0 * d)
    del vec, d, src, dst, order
    # the sampling directions: the same for every pair (so that a lattice stays isotropic),
    # turned by FACE_TURN of a step, where a square face in the frame of a lattice axis
    # comes out exact (16 directions: +4.9 % without the turn); for faces at random
    # orientation the polar sum is unbiased (mean error 2e-5 for squares and hexagons)
    phi = 2.0 * np.pi * (np.arange(n_angles) + FACE_TURN) / n_angles
    out = np.empty((n_pairs, n_angles))
    _face_kernel(x, r, i, j, cap, start, nbr, unit, plane, np.cos(phi), np.sin(phi), out)
    return out


@njit(cache=True, error_model="numpy", nogil=True)
def _face_kernel(x, r, pi, pj, cap, start, nbr, unit, plane, cos_m, sin_m, out):  # noqa: PLR0913
    """Fill ``out`` (pairs x angles) for :func:`face_radii`: per pair its in-plane frame, then
    both directed edges (i -> j over the neighbours of i, j -> i over those of j)."""
    n_ang = cos_m.size
    ue = np.empty(3)
    pv = np.empty(3)
    qv = np.empty(3)
    for p in range(pi.size):
        a, b = pi[p], pj[p]
        for m in range(n_ang):
            out[p, m] = np.inf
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
        empty = False
        for side in range(2):
            if side == 0:
                src, other, s_e, sign = a, b, s_ab, 1.0
            else:
                src, other, s_e, sign = b, a, dist - s_ab, -1.0
            ue[0], ue[1], ue[2] = sign * ax, sign * ay, sign * az
            for f in range(start[src], start[src + 1]):
                if nbr[f] == other:
                    continue
                cos = ue[0] * unit[f, 0] + ue[1] * unit[f, 1] + ue[2] * unit[f, 2]
                sin = np.sqrt(max(1.0 - cos * cos, 0.0))
                s_f = plane[f]
                if sin <= 1e-9:
                    # collinear: a nearer plane in front leaves no face around the axis
                    if s_f < cos * s_e:
                        empty = True
                        break
                    continue
                t = (s_f - cos * s_e) / sin
                # a plane on or in front of the axis point: the pair is at most an edge (or
                # off-axis) neighbour, and its gas belongs to the faces beside it
                if t <= 1e-9 * abs(s_e):
                    empty = True
                    break
                if t >= cap[p]:  # only planes nearer than the cap can bound the face
                    continue
                ck = 0.0
                sk = 0.0
                for c in range(3):
                    inplane = (unit[f, c] - cos * ue[c]) / sin
                    ck += inplane * pv[c]
                    sk += inplane * qv[c]
                for m in range(n_ang):
                    proj = ck * cos_m[m] + sk * sin_m[m]
                    if proj > 1e-6:
                        val = t / proj
                        if val < out[p, m]:
                            out[p, m] = val
            if empty:
                break
        if empty:
            for m in range(n_ang):
                out[p, m] = 0.0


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
