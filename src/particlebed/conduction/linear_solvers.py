"""Linear solvers of the FEM cube, as strategies (``ConductionProblem(mesh, solver=...)``).

A strategy is any object with the :class:`LinearSolver` method ``solve(A, b, x0, rtol,
hints) -> (x, iterations)`` for the symmetric positive definite system ``A x = b`` of the free
nodes. ``hints`` (:class:`SolveHints`) says what the problem knows and a solver may use: a key
per kind of solve, the log10 coefficients of the condition, the smoother's row blocks and the
coarse space of the solid pieces. Two strategies:

- :class:`AmgConjugateGradients` (the default): CG (``particlebed.numerics``, a fixed order of
  operations) preconditioned by classical AMG (pyamg's hierarchy, our compiled V-cycle in
  ``conduction/multigrid.py``, or pyamg's own with ``vcycle="pyamg"``), balanced with one
  constant per solid piece;
- :class:`~particlebed.numerics.solvers.DirectCholesky`: the envelope Cholesky factor of
  ``particlebed.numerics`` (the same numbers on every CPU), for small systems (verification,
  tests, a coarse lattice cell); the network takes it too.

A new solver is one class with that ``solve`` method, registered in :data:`LINEAR_SOLVERS`.
"""

import numpy as np
import scipy.sparse as sp

from particlebed.conduction.multigrid import CompiledCSR, RowBlocks, VCycle
from particlebed.errors import ParameterError, SolverError
from particlebed.numerics.solvers import DirectCholesky, LinearSolver, SolveHints

__all__ = [
    "LINEAR_SOLVERS",
    "PRECONDITIONERS",
    "AmgConjugateGradients",
    "DirectCholesky",
    "LinearSolver",
    "SolveHints",
    "classical_amg",
    "get_linear_solver",
    "smoothed_aggregation_amg",
]


class AmgConjugateGradients:
    """CG preconditioned by AMG, balanced with the solid pieces' coarse space (module
    docstring). Its settings are attributes (class defaults, or given to the constructor):

    ``preconditioner``: a key of :data:`PRECONDITIONERS` ("classical"); ``vcycle``:
    "compiled" (ours: the same numbers on every thread count) or "pyamg" (pyamg's own cycle,
    the fallback); ``coarse_space``: "solids" (one constant per connected piece of solid) or
    "none"; ``max_iterations`` (2000; the paper's cubes take 15-100); ``blas_threads`` (1;
    None leaves BLAS as it is); ``reuse_within`` and ``max_hierarchies`` (reuse of a stored
    hierarchy between conditions, off by default: see the attributes)."""

    name = "amg-cg"
    #: AMG hierarchies kept per key (one per pressure of a T x P grid; memory: each is about
    #: the size of the matrix) when :attr:`reuse_within` allows reuse.
    max_hierarchies = 3
    #: a stored AMG hierarchy preconditions a condition whose log10 coefficients (k_g / k_s,
    #: interface conductance or jump distance / k_s) are all within this of its own. 0, the
    #: default: every solve builds the hierarchy of its own matrix, so that its k does not
    #: depend on the conditions solved before it (reuse within a factor 100 saved 2 of 157 s
    #: over the paper's 21 conditions on the 4 D DEM cube of the 330 um paper bed).
    reuse_within = 0.0
    #: CG preconditioner, a key of :data:`PRECONDITIONERS`.
    preconditioner = "classical"
    #: "compiled" (conduction/multigrid.py's VCycle) or "pyamg" (pyamg's aspreconditioner)
    vcycle = "compiled"
    #: CG iterations before a solve gives up (SolverError); the paper's cubes take 15-100.
    max_iterations = 2000
    #: BLAS threads during CG (None: leave BLAS as it is).
    blas_threads: int | None = 1
    #: coarse space added to the AMG preconditioner: "solids" (one constant per connected
    #: piece of solid) or "none"
    coarse_space = "solids"

    _SETTINGS = (
        "max_hierarchies",
        "reuse_within",
        "preconditioner",
        "vcycle",
        "max_iterations",
        "blas_threads",
        "coarse_space",
    )

    def __init__(self, **settings) -> None:
        for name, value in settings.items():
            if name not in self._SETTINGS:
                raise ParameterError("solver setting", name, ", ".join(self._SETTINGS))
            setattr(self, name, value)
        if self.preconditioner not in PRECONDITIONERS:
            raise ParameterError("preconditioner", self.preconditioner, ", ".join(PRECONDITIONERS))
        if self.vcycle not in ("compiled", "pyamg"):
            raise ParameterError("vcycle", self.vcycle, "compiled or pyamg")
        if self.coarse_space not in ("solids", "none"):
            raise ParameterError("coarse_space", self.coarse_space, "solids or none")
        # AMG hierarchies per key, reused as the preconditioner of later conditions (the
        # matrix changes only in its coefficients): (size, preconditioner, CG iterations of
        # its first solve, log10 coefficients), the most recent last
        self._amg: dict[str, list[tuple]] = {}

    def forget(self, key: str | None = None) -> None:
        """Drop the stored hierarchies of ``key`` (None: all)."""
        if key is None:
            self._amg.clear()
        else:
            self._amg.pop(key, None)

    def solve(
        self, A: sp.csr_matrix, b: np.ndarray, x0: np.ndarray, rtol: float, hints: SolveHints
    ) -> tuple[np.ndarray, int]:
        """CG to the relative residual ``rtol`` from ``x0``, preconditioned by a stored
        hierarchy whose coefficients are within :attr:`reuse_within` of these, else by a new
        one (a stored one that needs over twice its first solve's iterations is replaced),
        and, given the coarse basis, balanced by the solid pieces.

        BLAS runs on ``blas_threads`` (1) here: CG's vector operations are too small to gain
        from more, and threads that spin beside another busy process (a second study worker)
        made every iteration about twice as slow (BENCHMARKS.md)."""
        from scipy.sparse.linalg import LinearOperator
        from threadpoolctl import threadpool_limits

        from particlebed.numerics import conjugate_gradients

        key, coeffs = hints.key, hints.coefficients
        plain = self.vcycle == "pyamg"
        stored = [h for h in self._amg.get(key, []) if h[0] == A.shape[0]]
        near = [h for h in stored if np.all(np.abs(h[3] - coeffs) < self.reuse_within)]
        entry = min(near, key=lambda h: np.abs(h[3] - coeffs).sum()) if near else None
        # CG's products on numba's threads (the same to the last bit as scipy's), its inner
        # products in a fixed order (particlebed.numerics: the same on every CPU)
        A_op = LinearOperator(A.shape, matvec=CompiledCSR(A).__matmul__, dtype=np.float64)
        with threadpool_limits(limits=self.blas_threads, user_api="blas"):
            for _attempt in (0, 1):
                if entry is None:
                    build = PRECONDITIONERS[self.preconditioner]
                    entry = (A.shape[0], build(A, hints.row_blocks, plain=plain), None, coeffs)
                it = 0

                def count(_):
                    nonlocal it
                    it += 1

                reused = entry[2] is not None
                limit = 2 * entry[2] + 20 if reused else self.max_iterations
                M = entry[1]
                if self.coarse_space == "solids" and hints.coarse_basis is not None:
                    M = _balanced(A, M, hints.coarse_basis())
                x, info = conjugate_gradients(
                    A_op.matvec, b, x0, M.matvec, rtol=rtol, maxiter=limit, callback=count
                )
                if info == 0 or not reused:
                    break
                stored = [h for h in stored if h is not entry]  # no longer fits: rebuild
                entry = None
        if info != 0:
            raise SolverError(
                f"CG did not reach the relative residual {rtol:g} in {it} iterations "
                f"({A.shape[0]} unknowns)"
            )
        if entry[2] is None and self.reuse_within > 0:
            stored = [*stored, (entry[0], entry[1], it, entry[3])][-self.max_hierarchies :]
        self._amg[key] = stored
        return x, it


def _balanced(A: sp.csr_matrix, M, Z: sp.csr_matrix):
    """The preconditioner M balanced with the coarse space Z (n x c):
    (I - QA) M (I - AQ) + Q with Q = Z (Z^T A Z)^-1 Z^T (symmetric). A Z is formed once (it has
    about one entry per row near a solid piece), so the balancing costs two sparse products far
    cheaper than one with A per application. (The additive M + Q took 28 instead of 15 CG
    iterations on the solid-only problem of a 2 D cube, BENCHMARKS.md.)"""
    from scipy.sparse.linalg import LinearOperator

    from particlebed.numerics import cholesky_factor, cholesky_solve

    if Z.shape[1] == 0:
        return M
    AZ = (A @ Z).tocsr()
    ZTA = AZ.T.tocsr()  # (A Z)^T = Z^T A: A is symmetric
    try:  # written out, not LAPACK's: the same factor on every CPU
        fac = cholesky_factor((Z.T @ AZ).toarray())
    except np.linalg.LinAlgError:  # a piece without a free conducting node: AMG alone
        return M
    ZT = Z.T.tocsr()

    def apply(r):
        y = cholesky_solve(fac, ZT @ r)
        v = M @ (r - AZ @ y)
        return v + Z @ (y - cholesky_solve(fac, ZTA @ v))

    return LinearOperator(A.shape, matvec=apply, dtype=float)


#: Blocks of the Gauss-Seidel smoother on the finer levels of the classical AMG V-cycle
#: (:func:`particlebed.conduction.multigrid.block_gauss_seidel`), slabs of the cube in z, each
#: swept on its own thread. The number is fixed, not the machine's: the same preconditioner,
#: and the same k, on any number of threads. 1: pyamg's Gauss-Seidel.
SMOOTHER_BLOCKS = 2


def classical_amg(A: sp.csr_matrix, row_blocks: RowBlocks | None = None, plain: bool = False):
    """Classical (Ruge-Stueben) AMG V-cycle for the SPD matrix ``A``: strength threshold 0.5,
    one forward Gauss-Seidel sweep before the coarse correction and one backward after (so the
    cycle is symmetric, as CG needs), in the ``row_blocks`` at once on the levels of 50,000
    rows or more (:class:`~particlebed.conduction.multigrid.VCycle`). Over the paper's grid on a
    330 um DEM cube it took half the time of smoothed aggregation (BENCHMARKS.md). In double
    precision: a single-precision hierarchy saved 20 % per CG iteration on the 4 D cube of the
    330 um paper bed, but on the first 5 D quick cube of that bed CG then did not converge in
    2000 iterations at 27 C, 760 Torr (19 in double; BENCHMARKS.md). ``plain``: pyamg's own
    V-cycle (``aspreconditioner``: its serial smoothers and pseudo-inverse coarse solve), the
    fallback that the compiled cycle is tested against."""
    import pyamg

    ml = pyamg.ruge_stuben_solver(
        A,
        strength=("classical", {"theta": 0.5}),
        presmoother=("gauss_seidel", {"sweep": "forward"}),
        postsmoother=("gauss_seidel", {"sweep": "backward"}),
        max_coarse=500,
    )
    return ml.aspreconditioner(cycle="V") if plain else VCycle(ml, row_blocks).as_operator()


def smoothed_aggregation_amg(
    A: sp.csr_matrix, row_blocks: RowBlocks | None = None, plain: bool = False
):
    """pyamg's smoothed aggregation with its defaults (symmetric Gauss-Seidel): the solver's
    first preconditioner, kept for comparison (``row_blocks`` is not used; ``plain``: pyamg's
    own V-cycle)."""
    import pyamg

    ml = pyamg.smoothed_aggregation_solver(A, symmetry="symmetric", max_coarse=500)
    return ml.aspreconditioner(cycle="V") if plain else VCycle(ml).as_operator()


#: CG preconditioners by name: each maps an SPD csr matrix (and the smoother's row blocks, or
#: None; ``plain=True``: pyamg's own cycle) to something CG can apply.
PRECONDITIONERS = {"classical": classical_amg, "smoothed_aggregation": smoothed_aggregation_amg}


#: The linear solvers by name: a class whose instances are :class:`LinearSolver` strategies.
LINEAR_SOLVERS: dict[str, type] = {"amg-cg": AmgConjugateGradients, "direct": DirectCholesky}


def get_linear_solver(solver: "str | LinearSolver | None") -> LinearSolver:
    """A strategy: ``solver`` itself, a new instance of the class registered by that name, or
    (None) the default :class:`AmgConjugateGradients`."""
    if solver is None:
        return AmgConjugateGradients()
    if isinstance(solver, str):
        if solver not in LINEAR_SOLVERS:
            raise ParameterError("solver", solver, ", ".join(LINEAR_SOLVERS))
        return LINEAR_SOLVERS[solver]()
    if not callable(getattr(solver, "solve", None)):
        raise ParameterError("solver", type(solver).__name__, "an object with a solve method")
    return solver
