"""The system matrix of a gas model without interface jumps (the Knudsen model and any other
:class:`~particlebed.physics.gas_models.GasModel` whose ``interface_jump`` is False),
assembled per condition in compiled code.

Every gas tetrahedron e conducts with the model's ``element_conductivity`` (the Knudsen
model's k_g / (1 + 2 g / l_e), ``physics.rarefaction``), l_e its pore size, g the jump
distance of the condition; every solid one with k_s. Solid and gas share their nodes (no
interface jump in these models). So, for the Knudsen model,

    A(k_s, k_g, g) = sum_e c_e K_e,    c_e = k_s (solid) or k_g / (1 + 2 g / l_e) (gas),

with K_e the P1 stiffness of element e. The sparsity pattern (every node pair that shares an
element) and each element's 16 positions in it are found once per mesh; a condition then
computes every K_e from its nodes and adds c_e K_e into the pattern (one compiled pass,
serial, so the sums come in a fixed order: the same matrix to the last bit every time). Each
element has its own exact weight: no pore-size classes, no interpolation.
"""

import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from particlebed.physics.gas_models import KNUDSEN, GasModel


class KnudsenOperator:
    """The Knudsen model's system matrix of one mesh, for any (k_s, k_g, g).

    ``points`` (3 x n) and ``tets`` (4 x m) in D, ``solid`` (m,) marks solid tetrahedra,
    ``pore_size_D`` (number of gas elements,) the pore size of each gas tetrahedron in the
    order they appear in ``tets``. Memory: the pattern (4 bytes per entry) and 80 bytes per
    element (its nodes and its 16 positions in the pattern).
    """

    def __init__(
        self,
        points: np.ndarray,
        tets: np.ndarray,
        solid: np.ndarray,
        pore_size_D: np.ndarray,
    ) -> None:
        n = points.shape[1]
        gas = np.nonzero(~solid)[0]
        pore = np.asarray(pore_size_D, float)
        if pore.shape != gas.shape:
            raise ValueError(f"pore_size_D has {pore.size} values for {gas.size} gas elements")
        self.points = np.ascontiguousarray(points, float)
        self.tets = np.ascontiguousarray(tets, np.int32)
        self.solid = np.asarray(solid, bool)
        # pores thinner than 1e-9 D conduct nothing at any pressure worth solving; no spheres
        # around (an infinite pore) means no reduction
        self.gas = gas
        self.gas_pore_size_D = np.clip(pore, 1e-9, np.inf)
        self.indptr, indices = _node_pattern(np.ascontiguousarray(tets, np.int64), n)
        self.indices = indices.astype(np.int32)  # memory: nodes < 2^31
        self.slots = _slots(self.tets, self.indptr, self.indices)
        self.n = n
        self.n_gas_elements = int(gas.size)

    def element_conductivities(
        self, k_s: float, k_g: float, jump_distance_D: float, gas_model: GasModel = KNUDSEN
    ) -> np.ndarray:
        """c_e of every element (W/m K): k_s in the solid, the gas model's conductivity at the
        element's pore size in the gas (k_g / (1 + 2 g / l_e) for the Knudsen model)."""
        c = np.where(self.solid, k_s, 0.0)
        if k_g != 0.0:
            c[self.gas] = gas_model.element_conductivity(k_g, self.gas_pore_size_D, jump_distance_D)
        return c

    def matrix(
        self, k_s: float, k_g: float, jump_distance_D: float, gas_model: GasModel = KNUDSEN
    ) -> sp.csr_matrix:
        """A = sum_e c_e K_e (W/m K; nondimensional lengths). With k_g = 0 the gas entries
        are explicit zeros on the common pattern."""
        c = self.element_conductivities(k_s, k_g, jump_distance_D, gas_model)
        data = _weighted_stiffness(self.points, self.tets, self.slots, c, self.indices.size)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))


@njit(cache=True)
def _weighted_stiffness(
    points: np.ndarray, tets: np.ndarray, slots: np.ndarray, c: np.ndarray, nnz: int
) -> np.ndarray:
    """Data of sum_e c_e K_e on the pattern: K_e = vol grad(phi_a) . grad(phi_b) of the linear
    tetrahedron e (the gradients from the cross products of its edges)."""
    data = np.zeros(nnz)
    g = np.empty((4, 3))
    x = np.empty((4, 3))
    for e in range(tets.shape[1]):
        if c[e] == 0.0:
            continue
        for k in range(4):
            for d in range(3):
                x[k, d] = points[d, tets[k, e]]
        ax, ay, az = x[1, 0] - x[0, 0], x[1, 1] - x[0, 1], x[1, 2] - x[0, 2]
        bx, by, bz = x[2, 0] - x[0, 0], x[2, 1] - x[0, 1], x[2, 2] - x[0, 2]
        cx, cy, cz = x[3, 0] - x[0, 0], x[3, 1] - x[0, 1], x[3, 2] - x[0, 2]
        # rows 1..3: (b x c, c x a, a x b) / det, the gradients of phi_1..phi_3
        g[1, 0], g[1, 1], g[1, 2] = by * cz - bz * cy, bz * cx - bx * cz, bx * cy - by * cx
        g[2, 0], g[2, 1], g[2, 2] = cy * az - cz * ay, cz * ax - cx * az, cx * ay - cy * ax
        g[3, 0], g[3, 1], g[3, 2] = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        det = ax * g[1, 0] + ay * g[1, 1] + az * g[1, 2]
        for d in range(3):
            g[1, d] /= det
            g[2, d] /= det
            g[3, d] /= det
            g[0, d] = -(g[1, d] + g[2, d] + g[3, d])
        w = c[e] * abs(det) / 6.0
        for a in range(4):
            for b in range(4):
                data[slots[e, 4 * a + b]] += w * (
                    g[a, 0] * g[b, 0] + g[a, 1] * g[b, 1] + g[a, 2] * g[b, 2]
                )
    return data


@njit(cache=True)
def _incidence(tets: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(start, incident): the elements of node i are incident[start[i]:start[i + 1]], in
    increasing order."""
    m = tets.shape[1]
    start = np.zeros(n + 1, np.int64)
    for e in range(m):
        for a in range(4):
            start[tets[a, e] + 1] += 1
    for i in range(n):
        start[i + 1] += start[i]
    incident = np.empty(4 * m, np.int64)
    fill = start[:-1].copy()
    for e in range(m):
        for a in range(4):
            v = tets[a, e]
            incident[fill[v]] = e
            fill[v] += 1
    return start, incident


#: Fixed chunks of rows for the parallel passes of :func:`_node_pattern` (each with its own
#: marker array; the pattern does not depend on how many threads run them).
_PATTERN_CHUNKS = 8


@njit(parallel=True, cache=True)
def _node_pattern(tets: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR pattern (indptr, sorted indices) of the node pairs that share an element of ``tets``
    (4 x m) on ``n`` nodes. Rows in parallel, in fixed chunks: the same pattern on any number
    of threads."""
    start, incident = _incidence(tets, n)
    chunks = _PATTERN_CHUNKS
    sizes = np.zeros(n + 1, np.int64)
    for ch in prange(chunks):
        seen = np.full(n, -1, np.int64)
        for i in range(ch * n // chunks, (ch + 1) * n // chunks):  # row sizes
            c = 0
            for q in range(start[i], start[i + 1]):
                for a in range(4):
                    v = tets[a, incident[q]]
                    if seen[v] != i:
                        seen[v] = i
                        c += 1
            sizes[i + 1] = c
    indptr = np.cumsum(sizes)
    indices = np.empty(indptr[n], np.int64)
    for ch in prange(chunks):
        seen = np.full(n, -1, np.int64)
        for i in range(ch * n // chunks, (ch + 1) * n // chunks):
            c = indptr[i]
            for q in range(start[i], start[i + 1]):
                for a in range(4):
                    v = tets[a, incident[q]]
                    if seen[v] != i:
                        seen[v] = i
                        indices[c] = v
                        c += 1
            indices[indptr[i] : indptr[i + 1]] = np.sort(indices[indptr[i] : indptr[i + 1]])
    return indptr, indices


@njit(parallel=True, cache=True)
def _slots(tets: np.ndarray, indptr: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(m, 16) positions in the pattern of the local pairs (a, b), row-major, of each element
    (32-bit: a pattern of up to 2^31 entries). Elements in parallel (each on its own)."""
    m = tets.shape[1]
    out = np.empty((m, 16), np.int32)
    for e in prange(m):
        for a in range(4):
            row = tets[a, e]
            lo, hi = indptr[row], indptr[row + 1]
            for b in range(4):
                out[e, 4 * a + b] = lo + np.searchsorted(indices[lo:hi], tets[b, e])
    return out
