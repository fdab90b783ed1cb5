"""The compiled products and V-cycle give pyamg's and scipy's numbers to the last bit, on any
number of numba threads."""

import numba
import numpy as np
import pyamg
import pytest
import scipy.sparse as sp

from particlebed.conduction.multigrid import CompiledCSR, VCycle, csr_matvec
from particlebed.conduction.solver import classical_amg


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
