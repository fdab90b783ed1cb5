"""Compiled sparse products on both cores, and the AMG V-cycle that uses them.

CG's time on a 4 D DEM cube is the AMG V-cycle, and about half of the V-cycle is plain
sparse matrix-vector products (residuals, restriction, prolongation), which scipy runs on one
core. :func:`csr_matvec` computes them in compiled code on all of numba's threads, one row per
thread at a time, with the row's sum in the same order as scipy's: the product is the same to
the last bit whatever the number of threads (tested), and about 1.6x faster on the 2-core
machine (BENCHMARKS.md). The column indices are read as unsigned integers: with numba's
signed indices every read checks for a negative (wrap-around) index, which made the same loop
twice as slow as scipy's.

:class:`VCycle` applies one V-cycle of a pyamg hierarchy exactly as pyamg's
``aspreconditioner`` does (the same smoothers, coarse solver and order of operations, so the
same result to the last bit, tested), with two differences in cost: its products are
:func:`csr_matvec`, and it skips the two residual norms that pyamg's ``solve`` computes around
every cycle (two products with the finest matrix per application, 70 of 310 ms on the 4 D cube
of the 330 um paper bed), which a preconditioner never uses.
"""

import numpy as np
import scipy.sparse as sp
from numba import njit, prange
from scipy.sparse.linalg import LinearOperator


@njit(parallel=True, cache=True)
def _csr_matvec(indptr, indices, data, x, out):  # pragma: no cover - compiled
    for i in prange(indptr.size - 1):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * x[indices[k]]
        out[i] = s


class CompiledCSR:
    """A csr matrix whose product with a vector is :func:`csr_matvec` (``A @ x``), for CG and
    the V-cycle; ``matrix`` is the scipy matrix itself (shared, not copied)."""

    def __init__(self, matrix: sp.csr_matrix) -> None:
        A = matrix if sp.isspmatrix_csr(matrix) or isinstance(matrix, sp.csr_array) else None
        if A is None:
            A = sp.csr_matrix(matrix)
        self.matrix = A
        self.shape = A.shape
        unsigned = {np.dtype(np.int32): np.uint32, np.dtype(np.int64): np.uint64}
        self._indptr = A.indptr.view(unsigned[A.indptr.dtype])
        self._indices = A.indices.view(unsigned[A.indices.dtype])
        self._data = np.ascontiguousarray(A.data, np.float64)

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        return csr_matvec(self, x)


def csr_matvec(A: "CompiledCSR | sp.csr_matrix", x: np.ndarray) -> np.ndarray:
    """A x for a csr matrix (or :class:`CompiledCSR`) and a vector of float64, on numba's
    threads; bit-identical to scipy's ``A @ x``."""
    C = A if isinstance(A, CompiledCSR) else CompiledCSR(A)
    x = np.ascontiguousarray(x, np.float64)
    if x.shape != (C.shape[1],):
        raise ValueError(f"x has shape {x.shape}, the matrix {C.shape}")
    out = np.empty(C.shape[0])
    _csr_matvec(C._indptr, C._indices, C._data, x, out)
    return out


class VCycle:
    """One V-cycle of the pyamg hierarchy ``ml`` (a ``MultilevelSolver``) from a zero initial
    guess, as a preconditioner: ``M @ b``. The same numbers as ``ml.aspreconditioner("V")``
    (pyamg's own smoothers and coarse solver), with compiled products and without pyamg's
    residual norms. ``as_operator()`` gives the scipy LinearOperator for CG."""

    def __init__(self, ml) -> None:
        self.ml = ml
        self._A = [CompiledCSR(level.A) for level in ml.levels]
        self._R = [CompiledCSR(level.R) for level in ml.levels[:-1]]
        self._P = [CompiledCSR(level.P) for level in ml.levels[:-1]]
        self.shape = ml.levels[0].A.shape

    def __matmul__(self, b: np.ndarray) -> np.ndarray:
        b = np.ravel(np.asarray(b, np.float64))
        if len(self.ml.levels) == 1:
            return np.asarray(self.ml.coarse_solver(self.ml.levels[0].A, b)).ravel()
        x = np.zeros_like(b)
        self._cycle(0, x, b)
        return x

    def _cycle(self, lvl: int, x: np.ndarray, b: np.ndarray) -> None:
        """pyamg's ``MultilevelSolver.__solve`` for the V-cycle, step for step."""
        level = self.ml.levels[lvl]
        level.presmoother(level.A, x, b)
        residual = b - csr_matvec(self._A[lvl], x)
        coarse_b = csr_matvec(self._R[lvl], residual)
        coarse_x = np.zeros_like(coarse_b)
        if lvl == len(self.ml.levels) - 2:
            coarse_x[:] = self.ml.coarse_solver(self.ml.levels[-1].A, coarse_b)
        else:
            self._cycle(lvl + 1, coarse_x, coarse_b)
        x += csr_matvec(self._P[lvl], coarse_x)
        level.postsmoother(level.A, x, b)

    def as_operator(self) -> LinearOperator:
        return LinearOperator(self.shape, matvec=self.__matmul__, dtype=np.float64)
