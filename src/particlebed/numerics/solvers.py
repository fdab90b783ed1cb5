"""Linear solver strategies: the protocol that the FEM cube and the network share, and the
direct solver that both can use.

A strategy is any object with a ``name`` and the method ``solve(A, b, x0, rtol, hints) ->
(x, iterations)`` for a symmetric positive definite system ``A x = b`` (scipy csr), started
from ``x0`` and solved to the relative residual ``rtol`` where it iterates. ``hints``
(:class:`SolveHints`) says what the caller knows and a solver may use; ``forget(key)`` drops
whatever it keeps between solves. The FEM's CG with AMG is
``particlebed.conduction.linear_solvers.AmgConjugateGradients``, the network's
``particlebed.network.solver.SmoothedAggregationCG``.
"""

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import scipy.sparse as sp

from particlebed.errors import ParameterError


@dataclass(frozen=True)
class SolveHints:
    """What a :class:`~particlebed.conduction.solver.ConductionProblem` tells its solver about
    one system: ``key`` (the kind of solve: "gas", "vacuum", ...), ``coefficients`` (log10 of
    k_g / k_s and of the interface conductance or jump distance / k_s), ``row_blocks`` (the
    free nodes' slabs for a blocked smoother, or None) and ``coarse_basis`` (a callable giving
    the indicator columns of the solid pieces on the free nodes, in the system's order)."""

    key: str = "default"
    coefficients: np.ndarray = field(default_factory=lambda: np.zeros(2))
    row_blocks: object | None = None
    coarse_basis: Callable[[], sp.csr_matrix] | None = None


class LinearSolver(Protocol):
    """A linear solver strategy (module docstring)."""

    name: str

    def solve(
        self, A: sp.csr_matrix, b: np.ndarray, x0: np.ndarray, rtol: float, hints: SolveHints
    ) -> tuple[np.ndarray, int]: ...

    def forget(self, key: str | None = None) -> None: ...


class DirectCholesky:
    """The envelope (skyline) Cholesky factor after reverse Cuthill-McKee
    (``particlebed.numerics.EnvelopeCholesky``): exact to rounding, the same numbers on every
    CPU, for systems of at most ``max_unknowns`` (default 20,000: its fill grows fast with
    the size of a 3-D mesh). Iterations are reported as 0."""

    name = "direct"

    def __init__(self, max_unknowns: int = 20_000) -> None:
        self.max_unknowns = int(max_unknowns)

    def forget(self, key: str | None = None) -> None:
        """Nothing is kept between solves."""

    def solve(
        self, A: sp.csr_matrix, b: np.ndarray, x0: np.ndarray, rtol: float, hints: SolveHints
    ) -> tuple[np.ndarray, int]:
        from particlebed.numerics import EnvelopeCholesky

        if A.shape[0] > self.max_unknowns:
            raise ParameterError(
                "solver",
                f"direct for {A.shape[0]} unknowns",
                f"amg-cg above {self.max_unknowns} unknowns (the direct factor's fill)",
            )
        return EnvelopeCholesky(A).solve(b), 0
