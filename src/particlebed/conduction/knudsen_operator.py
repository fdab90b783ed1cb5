"""The system matrix of the Knudsen gas model, assembled once and recombined per condition.

Every gas tetrahedron e conducts with k_g / (1 + 2 g / l_e) (``physics.rarefaction``), l_e its
pore size, g the jump distance of the condition. Solid and gas share their nodes (no interface
jump in this model). The gas elements are sorted into pore-size classes l_c, spaced by a
factor ``class_ratio`` on a log scale, and each element's stiffness is split between the two
classes around it with hat-function weights in log l. Then, for any g,

    A(k_s, k_g, g) = k_s K_s + k_g sum_c w_c(g) K_c,    w_c = 1 / (1 + 2 g / l_c),

and the element's own weight 1 / (1 + 2 g / l_e) is interpolated linearly in s = ln l between
its classes. w is a logistic function of s - ln 2g, whose second derivative is at most 0.0962,
so the interpolation error is at most 0.0962 h^2 / 8 with h = ln(class_ratio): 6e-4 of k_g at
the default ratio 1.25, for every element and every condition.

All matrices live on one sparsity pattern (that of the whole mesh), so a condition costs one
sparse matrix-vector product with the (pattern x classes) operator and no sparse additions.
"""

import numpy as np
import scipy.sparse as sp
from numba import njit


def p1_stiffness(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Element stiffness matrices of linear tetrahedra, (m, 4, 4): vol grad(phi_i) . grad(phi_j)
    for nodes ``points`` (3 x n) and elements ``tets`` (4 x m), in the units of the points
    (a conductivity of 1)."""
    X = np.moveaxis(points[:, tets], 2, 0)  # (m, 3, 4)
    J = X[:, :, 1:] - X[:, :, :1]  # columns: edges from node 0
    inv = np.linalg.inv(J)  # rows: gradients of the barycentric coordinates 1..3
    G = np.empty((J.shape[0], 4, 3))
    G[:, 1:, :] = inv
    G[:, 0, :] = -inv.sum(axis=1)
    vol = np.abs(np.linalg.det(J)) / 6.0
    return vol[:, None, None] * (G @ G.transpose(0, 2, 1))


class KnudsenOperator:
    """Solid matrix and pore-size-class gas matrices of one mesh on a common pattern.

    ``points`` (3 x n) and ``tets`` (4 x m) in D, ``solid`` (m,) marks solid tetrahedra,
    ``pore_size_D`` (number of gas elements,) the pore size of each gas tetrahedron in the
    order they appear in ``tets``.
    """

    #: Elements processed at a time while assembling (memory: about 1 kB each).
    chunk = 500_000

    def __init__(
        self,
        points: np.ndarray,
        tets: np.ndarray,
        solid: np.ndarray,
        pore_size_D: np.ndarray,
        class_ratio: float = 1.25,
    ) -> None:
        n = points.shape[1]
        gas = np.nonzero(~solid)[0]
        pore = np.asarray(pore_size_D, float)
        if pore.shape != gas.shape:
            raise ValueError(f"pore_size_D has {pore.size} values for {gas.size} gas elements")
        # pores thinner than 1e-9 D conduct nothing at any pressure worth solving
        s = np.log(np.clip(pore, 1e-9, 1e6))  # no spheres around: no reduction
        self.h = float(np.log(class_ratio))
        s0 = float(s.min()) if s.size else 0.0
        pos = (s - s0) / self.h
        lower = np.floor(pos).astype(np.int64)
        frac = pos - lower
        n_classes = int(lower.max()) + 2 if s.size else 1
        self.class_pore_size_D = np.exp(s0 + self.h * np.arange(n_classes))
        # common pattern: every node pair that shares an element (compiled: the sparse-matrix
        # route made 16 index pairs per element and took 4x the time and most of the memory)
        self.indptr, self.indices = _node_pattern(np.ascontiguousarray(tets, np.int64), n)
        self.n = n
        nnz = self.indices.size
        self.solid_data = np.zeros(nnz)
        blocks = []
        for start in range(0, tets.shape[1], self.chunk):
            el = np.arange(start, min(start + self.chunk, tets.shape[1]))
            t = tets[:, el]
            local = p1_stiffness(points, t).reshape(len(el), 16)
            slot = _slots(np.ascontiguousarray(t, np.int64), self.indptr, self.indices)
            is_solid = solid[el]
            if is_solid.any():
                self.solid_data += np.bincount(
                    slot[is_solid].ravel(), weights=local[is_solid].ravel(), minlength=nnz
                )
            g_el = ~is_solid
            if g_el.any():
                gi = np.searchsorted(gas, el[g_el])  # positions among the gas elements
                lo, f = lower[gi], frac[gi]
                sl, loc = slot[g_el], local[g_el]
                r = np.concatenate([sl.ravel(), sl.ravel()])
                c = np.concatenate([np.repeat(lo, 16), np.repeat(lo + 1, 16)])
                v = np.concatenate([(loc * (1 - f)[:, None]).ravel(), (loc * f[:, None]).ravel()])
                blocks.append(sp.csr_matrix((v, (r, c)), shape=(nnz, n_classes)))
        self.gas_classes = sum(blocks[1:], blocks[0]) if blocks else sp.csr_matrix((nnz, 1))
        self.n_gas_elements = int(gas.size)

    @property
    def n_classes(self) -> int:
        return int(self.class_pore_size_D.size)

    def class_weights(self, jump_distance_D: float) -> np.ndarray:
        """w_c = 1 / (1 + 2 g / l_c) for the jump distance g (in D)."""
        return self.class_pore_size_D / (self.class_pore_size_D + 2.0 * jump_distance_D)

    def matrix(self, k_s: float, k_g: float, jump_distance_D: float) -> sp.csr_matrix:
        """A = k_s K_s + k_g sum_c w_c K_c (W/m K; nondimensional lengths)."""
        data = k_s * self.solid_data
        if k_g != 0.0:
            data = data + k_g * (self.gas_classes @ self.class_weights(jump_distance_D))
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))


@njit(cache=True)
def _node_pattern(tets: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR pattern (indptr, sorted indices) of the node pairs that share an element of ``tets``
    (4 x m) on ``n`` nodes."""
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
    seen = np.full(n, -1, np.int64)
    indptr = np.zeros(n + 1, np.int64)
    for i in range(n):  # row sizes
        c = 0
        for q in range(start[i], start[i + 1]):
            for a in range(4):
                v = tets[a, incident[q]]
                if seen[v] != i:
                    seen[v] = i
                    c += 1
        indptr[i + 1] = indptr[i] + c
    indices = np.empty(indptr[n], np.int64)
    seen[:] = -1
    for i in range(n):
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


@njit(cache=True)
def _slots(tets: np.ndarray, indptr: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(m, 16) positions in the pattern of the local pairs (a, b), row-major, of each element."""
    m = tets.shape[1]
    out = np.empty((m, 16), np.int64)
    for e in range(m):
        for a in range(4):
            row = tets[a, e]
            lo, hi = indptr[row], indptr[row + 1]
            for b in range(4):
                out[e, 4 * a + b] = lo + np.searchsorted(indices[lo:hi], tets[b, e])
    return out
