"""The compiled products and V-cycle give pyamg's and scipy's numbers to the last bit, on any
number of numba threads."""

import numba
import numpy as np
import pyamg
import pytest
import scipy.sparse as sp

from particlebed.conduction import multigrid
from particlebed.conduction.linear_solvers import classical_amg
from particlebed.conduction.multigrid import (
    CompiledCSR,
    RowBlocks,
    VCycle,
    block_gauss_seidel,
    csr_matvec,
    slab_order,
)
from particlebed.numerics import cholesky_factor, cholesky_solve


def _poisson():
    return pyamg.gallery.poisson((18, 18, 18), format="csr")


@pytest.fixture(params=[1, 2])
def threads(request):
    before = numba.get_num_threads()
    numba.set_num_threads(min(request.param, numba.config.NUMBA_NUM_THREADS))
    yield request.param
    numba.set_num_threads(before)


def test_product_is_scipys_to_the_bit(threads):
    rng = np.random.default_rng(3)
    A = sp.random(700, 500, density=0.02, format="csr", random_state=4)
    x = rng.standard_normal(500)
    assert np.array_equal(csr_matvec(A, x), A @ x)
    assert np.array_equal(CompiledCSR(A) @ x, A @ x)
    A64 = sp.csr_matrix((A.data, A.indices.astype(np.int64), A.indptr.astype(np.int64)), A.shape)
    assert np.array_equal(csr_matvec(A64, x), A @ x)
    big = sp.random(3000, 3000, density=0.03, format="csr", random_state=5)  # the parallel path
    assert big.nnz >= multigrid.PARALLEL_MIN_NNZ
    y = rng.standard_normal(3000)
    assert np.array_equal(csr_matvec(big, y), big @ y)


def test_product_checks_the_vector_length():
    with pytest.raises(ValueError, match="shape"):
        csr_matvec(sp.eye(4, format="csr"), np.ones(3))


@pytest.mark.parametrize("solver", ["classical", "aggregation"])
def test_vcycle_is_pyamgs_preconditioner_to_the_bit(threads, solver):
    A = _poisson()
    if solver == "classical":
        ml = pyamg.ruge_stuben_solver(
            A,
            strength=("classical", {"theta": 0.5}),
            presmoother=("gauss_seidel", {"sweep": "forward"}),
            postsmoother=("gauss_seidel", {"sweep": "backward"}),
            max_coarse=50,
        )
    else:
        ml = pyamg.smoothed_aggregation_solver(A, symmetry="symmetric", max_coarse=50)
    assert len(ml.levels) >= 3  # the recursion, not only the coarse solve, is compared
    b = np.random.default_rng(5).random(A.shape[0])
    pinv = ml.aspreconditioner(cycle="V") @ b  # pyamg's coarse solve: LAPACK's pseudo-inverse
    np.testing.assert_allclose(VCycle(ml) @ b, pinv, rtol=1e-10)

    def cholesky(A, b):  # the VCycle's coarse solve, given to pyamg
        return cholesky_solve(cholesky_factor(A.toarray()), np.ravel(b))

    ml.coarse_solver = cholesky
    assert np.array_equal(VCycle(ml) @ b, ml.aspreconditioner(cycle="V") @ b)


def test_one_level_hierarchy_is_the_coarse_solve():
    A = pyamg.gallery.poisson((5, 5), format="csr")
    ml = pyamg.ruge_stuben_solver(A, max_coarse=100)
    assert len(ml.levels) == 1
    b = np.arange(A.shape[0], dtype=float)
    np.testing.assert_allclose(A @ (VCycle(ml) @ b), b, rtol=1e-10, atol=1e-10)


def test_the_preconditioner_solves_with_cg():
    """classical_amg's operator preconditions CG to the answer (independent check: a direct
    solve)."""
    from scipy.sparse.linalg import cg, spsolve

    A = _poisson()
    b = np.ones(A.shape[0])
    x, info = cg(A, b, rtol=1e-10, atol=0.0, M=classical_amg(A), maxiter=50)
    assert info == 0
    np.testing.assert_allclose(x, spsolve(A.tocsc(), b), rtol=1e-8)


def _rs(A):
    return pyamg.ruge_stuben_solver(
        A,
        strength=("classical", {"theta": 0.5}),
        presmoother=("gauss_seidel", {"sweep": "forward"}),
        postsmoother=("gauss_seidel", {"sweep": "backward"}),
        max_coarse=50,
    )


@pytest.mark.parametrize("sweep", ["forward", "backward"])
def test_one_block_is_pyamgs_gauss_seidel_to_the_bit(sweep):
    A = _poisson()
    rng = np.random.default_rng(7)
    b, x0 = rng.random(A.shape[0]), rng.random(A.shape[0])
    ours, theirs = x0.copy(), x0.copy()
    block_gauss_seidel(CompiledCSR(A), ours, b, sweep == "forward", RowBlocks([0, A.shape[0]]))
    pyamg.relaxation.relaxation.gauss_seidel(A, theirs, b, sweep=sweep)
    assert np.array_equal(ours, theirs)


def test_slabs_split_the_rows_evenly_by_the_coordinate():
    z = np.random.default_rng(8).random(1001)
    order, blocks = slab_order(z, 2)
    assert blocks.blocks == 2 and blocks.rows == 1001
    lo, hi = order[: blocks.bounds[1]], order[blocks.bounds[1] :]
    assert abs(lo.size - 500) <= 1
    assert z[lo].max() < z[hi].min()
    assert np.all(np.diff(lo) > 0) and np.all(np.diff(hi) > 0)  # each slab in its own order
    np.testing.assert_array_equal(np.sort(order), np.arange(1001))
    splitting = np.arange(1001) % 3 == 0
    coarse = blocks.coarse(splitting)
    np.testing.assert_array_equal(coarse.bounds, [0, splitting[:501].sum(), splitting.sum()])
    with pytest.raises(ValueError, match="bounds"):
        RowBlocks([0, 5, 3])
    with pytest.raises(ValueError, match="rows"):
        block_gauss_seidel(
            CompiledCSR(sp.eye(4, format="csr")), np.zeros(4), np.ones(4), True, RowBlocks([0, 3])
        )


def _grid_z(A):
    """z of the rows of pyamg's poisson((18, 18, 18)) grid (x fastest)."""
    return np.arange(A.shape[0]) // (18 * 18)


def test_blocked_vcycle_is_symmetric_and_thread_independent(threads):
    A = _poisson()
    order, blocks = slab_order(_grid_z(A), 2)
    assert np.array_equal(order, np.arange(A.shape[0]))  # z rises with the row already
    V = VCycle(_rs(A), blocks, block_min_rows=100)
    assert sum(b is not None for b in V._blocks) >= 2  # blocked below the finest level too
    rng = np.random.default_rng(9)
    u, v = rng.random(A.shape[0]), rng.random(A.shape[0])
    assert u @ (V @ v) == pytest.approx(v @ (V @ u), rel=1e-12)
    numba.set_num_threads(1)
    one = V @ u
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    assert np.array_equal(V @ u, one)


def test_blocked_smoother_preconditions_cg_about_as_well():
    """Slabs couple across one plane of nodes: CG needs at most two more iterations than with
    pyamg's Gauss-Seidel, and reaches the direct solution."""
    from scipy.sparse.linalg import cg, spsolve

    A = _poisson()
    b = np.ones(A.shape[0])
    ml = _rs(A)
    its = {}
    for name, blocks in (("plain", None), ("slabs", slab_order(_grid_z(A), 2)[1])):
        count = []
        M = VCycle(ml, blocks, block_min_rows=100).as_operator()
        x, info = cg(A, b, rtol=1e-10, atol=0.0, M=M, callback=count.append)
        assert info == 0
        np.testing.assert_allclose(x, spsolve(A.tocsc(), b), rtol=1e-8)
        its[name] = len(count)
    assert its["slabs"] <= its["plain"] + 2
