"""Exact effective conductivity of cubic arrays of spheres by Rayleigh's multipole method.

This is the reference the FEM solver is verified against, computed by a method
that shares nothing with the finite elements: the potential around every sphere is expanded in
solid harmonics, the regular part at one sphere is the applied field plus the singular fields of
all the others (Rayleigh's identity, lattice sums), and the boundary conditions on the sphere
close the system (Rayleigh 1892; McPhedran and McKenzie 1978, Proc. R. Soc. A 359, 45).

Conventions (Greengard's normalisation of the spherical harmonics)::

    Y_n^m(theta, phi) = sqrt((n-|m|)!/(n+|m|)!) P_n^|m|(cos theta) exp(i m phi)

Around the sphere at the origin the matrix potential is
``V = sum L_n^m r^n Y_n^m + sum O_n^m r^-(n+1) Y_n^m``. Continuity of V and of k dV/dr on the
sphere of radius a gives ``O_n^m = -a^(2n+1) n (s - 1)/(n s + n + 1) L_n^m`` with s = k_s/k_m.
The far field of a sphere at lattice point p, expanded about the origin (multipole-to-local
translation), is summed over the lattice; the dipole-dipole sum (order 2) is conditionally
convergent and is replaced by the Lorentz cavity field -4 pi/3 P of the macroscopic
polarisation P (for a cubic lattice the discrete part vanishes). The effective conductivity
along a cube axis is then ``k/k_m = 1 + 3 f beta L_1^0 / G`` with beta = (s-1)/(s+2) and G the
applied (mean) potential gradient.

The lattice sums S_N^M = sum_p Y_N^M(p)/|p|^(N+1) (N >= 4) are summed directly over a cube of
lattice points and the remainder is replaced by the integral over the continuum outside it.
Accuracy: truncation at order ``order`` converges geometrically; ``simple_cubic_multipole`` stops
when two successive orders agree to ``tolerance``.

The body- and face-centred cubic lattices (McKenzie, McPhedran and Derrick 1978, Proc. R. Soc. A
362, 211) are the same computation over their own lattice points (:func:`cubic_multipole`):
they have the full cubic symmetry, so the same sums vanish and the dipole sum is again the
Lorentz field. Their points are scaled to one sphere per unit volume and summed over a cube of
whole conventional cells centred on a lattice point, the points on its faces, edges and corners
weighted 1/2, 1/4 and 1/8 (each cell then holds its points symmetrically about its centre, as
the simple-cubic cube does), and the continuum tail starts at that cube's faces.
"""

from dataclasses import dataclass
from functools import lru_cache
from math import lgamma, pi, sqrt

import numpy as np
from scipy.special import sph_harm_y

from particlebed.errors import ParameterError, check_range

SIMPLE_CUBIC_CLOSE_PACKED = pi / 6
#: Close packing (touching spheres) of each cubic lattice, the volume fraction's upper bound.
CLOSE_PACKED = {"sc": pi / 6, "bcc": pi * sqrt(3.0) / 8.0, "fcc": pi / (3.0 * sqrt(2.0))}
#: Points of each lattice per conventional cubic cell of edge 1.
_BASIS = {"sc": 1, "bcc": 2, "fcc": 4}


def greengard_harmonic(n: int, m: int, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Y_n^m in Greengard's normalisation (no Condon-Shortley phase); theta polar, phi azimuth."""
    mm = abs(m)
    y = sph_harm_y(n, mm, theta, phi) * sqrt(4.0 * pi / (2 * n + 1)) * (-1.0) ** mm
    return np.conj(y) if m < 0 else y


def _a_coefficient_log(n: int, m: int) -> float:
    """log |A_n^m| with A_n^m = (-1)^n / sqrt((n-m)! (n+m)!)."""
    return -0.5 * (lgamma(n - m + 1) + lgamma(n + m + 1))


def multipole_to_local(j: int, k: int, n: int, m: int) -> complex:
    """Coefficient c with L_j^k = sum O_n^m c Y_{j+n}^{m-k}(p) / |p|^(j+n+1).

    Greengard and Rokhlin's translation of a multipole expansion about p (coefficients O_n^m of
    Y_n^m / r^(n+1)) into a local expansion about the origin (coefficients L_j^k of r^j Y_j^k).
    """
    if abs(m - k) > j + n:
        return 0.0j
    phase = 1j ** (abs(k - m) - abs(k) - abs(m))
    sign = (-1.0) ** n  # the signs (-1)^n of the three A's and of the (-1)^n divisor
    log_mag = _a_coefficient_log(n, m) + _a_coefficient_log(j, k) - _a_coefficient_log(j + n, m - k)
    return phase * sign * np.exp(log_mag)


def _cube_points(half_width: int, lattice: str = "sc") -> tuple[np.ndarray, np.ndarray]:
    """The lattice's points (one per unit volume, origin left out) in the cube of
    ``half_width`` whole conventional cells about the origin, and their weights (1/2 on the
    cube's faces, 1/4 on its edges, 1/8 at its corners; all 1 for the simple-cubic lattice,
    whose points are the cells' centres), with the cube's half-side."""
    if lattice == "sc":
        r = np.arange(-half_width, half_width + 1, dtype=float)
        p = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
        p = p[np.any(p != 0.0, axis=1)]
        return p, np.ones(len(p)), half_width + 0.5
    # half-cell units: BCC = all-even or all-odd triples, FCC = triples of even sum
    m = 2 * half_width + 1
    r = np.arange(-m, m + 1)
    q = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
    if lattice == "bcc":
        q = q[np.all(q % 2 == 0, axis=1) | np.all(q % 2 == 1, axis=1)]
    else:
        q = q[q.sum(axis=1) % 2 == 0]
    q = q[np.any(q != 0, axis=1)]
    weight = np.prod(np.where(np.abs(q) == m, 0.5, 1.0), axis=1)
    scale = 0.5 * _BASIS[lattice] ** (1.0 / 3.0)  # half cells -> one point per unit volume
    return q * scale, weight, m * scale


def _spherical(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rho = np.linalg.norm(points, axis=1)
    theta = np.arccos(np.clip(points[:, 2] / rho, -1.0, 1.0))
    phi = np.arctan2(points[:, 1], points[:, 0])
    return rho, theta, phi


@lru_cache(maxsize=4)
def _continuum_weights(
    n_theta: int = 200,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Quadrature on the unit sphere (Gauss-Legendre in cos theta x trapezoid in phi): theta,
    phi, weights and max(|x|, |y|, |z|) of each direction (the cube's face distance)."""
    x, w = np.polynomial.legendre.leggauss(n_theta)
    n_phi = 2 * n_theta
    phi = 2.0 * pi * np.arange(n_phi) / n_phi
    theta = np.arccos(x)
    tt, pp = np.meshgrid(theta, phi, indexing="ij")
    ww = np.repeat(w[:, None], n_phi, axis=1) * (2.0 * pi / n_phi)
    t, p = tt.ravel(), pp.ravel()
    u = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=1)
    return t, p, ww.ravel(), np.max(np.abs(u), axis=1)


def _half_width(order: int) -> int:
    """Direct-sum cube for S_N: the continuum tail is already below 1e-9 of S_N for these."""
    return 12 if order <= 6 else (6 if order <= 12 else 4)


def simple_cubic_lattice_sum(order: int, m: int, half_width: int | None = None) -> complex:
    """S_N^M = sum over the simple-cubic lattice (spacing 1, origin left out) of Y_N^M/|p|^(N+1)
    (:func:`cubic_lattice_sum`)."""
    return cubic_lattice_sum(order, m, "sc", half_width)


def cubic_lattice_sum(
    order: int, m: int, lattice: str = "sc", half_width: int | None = None
) -> complex:
    """S_N^M = sum over the lattice's points (one per unit volume, origin left out) of
    Y_N^M/|p|^(N+1).

    Absolutely convergent for N >= 3. Summed over the cube of ``half_width`` conventional cells
    (:func:`_cube_points`); the rest is the integral of the same function over the continuum
    outside the cube of half-side h, which in spherical coordinates is
    h^(2-N)/(N-2) * integral of Y_N^M max(|x|, |y|, |z|)^(N-2) over the unit sphere.
    """
    if order < 3:
        raise ParameterError("order", order, ">= 3 (lower orders are conditionally convergent)")
    half_width = _half_width(order) if half_width is None else half_width
    rho, theta, phi, weight, h = _sph_cache(half_width, lattice)
    direct = np.sum(weight * greengard_harmonic(order, m, theta, phi) / rho ** (order + 1))
    t, p, w, u_max = _continuum_weights()
    face = u_max ** (order - 2)
    tail = h ** (2 - order) / (order - 2) * np.sum(w * face * greengard_harmonic(order, m, t, p))
    return complex(direct + tail)


@lru_cache(maxsize=8)
def _sph_cache(half_width: int, lattice: str = "sc"):
    points, weight, h = _cube_points(half_width, lattice)
    return (*_spherical(points), weight, h)


_SUMS: dict[tuple[str, int, int], complex] = {}


def _lattice_sums(max_order: int, lattice: str = "sc") -> dict[tuple[int, int], complex]:
    """S_N^M for even N in 4..max_order and M a multiple of 4 (all others vanish by symmetry)."""
    for big_n in range(4, max_order + 1, 2):
        for big_m in range(-big_n, big_n + 1):
            if big_m % 4 == 0 and (lattice, big_n, big_m) not in _SUMS:
                _SUMS[(lattice, big_n, big_m)] = cubic_lattice_sum(big_n, big_m, lattice)
    return {(n, m): v for (lat, n, m), v in _SUMS.items() if lat == lattice and n <= max_order}


@dataclass(frozen=True)
class MultipoleResult:
    """Effective conductivity of a cubic array along a cube axis (any direction: cubic arrays
    are isotropic)."""

    k_eff_W_mK: float
    ratio_to_matrix: float
    order: int
    change_from_previous_order: float
    volume_fraction: float


def _solve(ratio: float, volume_fraction: float, order: int, lattice: str = "sc") -> float:
    """k/k_m for the multipoles n <= order (odd n, m a multiple of 4 by the cubic symmetry)."""
    a = (3.0 * volume_fraction / (4.0 * pi)) ** (1.0 / 3.0)
    index = [(n, m) for n in range(1, order + 1, 2) for m in range(-n, n + 1) if m % 4 == 0]
    sums = _lattice_sums(2 * order, lattice)
    size = len(index)
    # Unknowns y_n^m = L_n^m a^(n-1) / G (the field at the sphere surface, scaled).
    matrix = np.eye(size, dtype=complex)
    rhs = np.zeros(size, dtype=complex)
    tau = {n: n * (ratio - 1.0) / (n * ratio + n + 1.0) for n, _ in index}
    for row, (j, k) in enumerate(index):
        if (j, k) == (1, 0):
            rhs[row] = 1.0
            # Lorentz cavity field: -4 pi/3 * O_1^0 per unit cell volume, O = -a^3 tau_1 L.
            matrix[row, row] -= 4.0 * pi / 3.0 * a**3 * tau[1]
        for col, (n, m) in enumerate(index):
            if j + n < 4:
                continue
            s = sums.get((j + n, m - k), 0.0)
            if s == 0.0:
                continue
            c = multipole_to_local(j, k, n, m)
            matrix[row, col] += c * s * tau[n] * a ** (j + n + 1)
    y = np.linalg.solve(matrix, rhs)
    beta = (ratio - 1.0) / (ratio + 2.0)
    return float(1.0 + 3.0 * volume_fraction * beta * y[index.index((1, 0))].real)


def simple_cubic_multipole(
    volume_fraction: float,
    k_sphere: float,
    k_matrix: float,
    tolerance: float = 1e-6,
    max_order: int = 61,
) -> MultipoleResult:
    """Effective conductivity (W/m K) of spheres of k_sphere on a simple-cubic lattice in k_matrix
    (:func:`cubic_multipole`; non-touching spheres: volume_fraction < pi/6)."""
    return cubic_multipole("sc", volume_fraction, k_sphere, k_matrix, tolerance, max_order)


def cubic_multipole(
    lattice: str,
    volume_fraction: float,
    k_sphere: float,
    k_matrix: float,
    tolerance: float = 1e-6,
    max_order: int = 61,
) -> MultipoleResult:
    """Effective conductivity (W/m K) of spheres of k_sphere on a cubic lattice ("sc", "bcc" or
    "fcc") in k_matrix.

    Non-touching spheres: volume_fraction below the lattice's close packing
    (:data:`CLOSE_PACKED`). Raises the multipole order in steps of 2 until two successive
    values agree to ``tolerance`` (relative) or ``max_order`` is reached.
    """
    if lattice not in CLOSE_PACKED:
        raise ParameterError("lattice", lattice, "one of " + ", ".join(CLOSE_PACKED))
    f = check_range(
        "volume_fraction", volume_fraction, 0.0, CLOSE_PACKED[lattice], high_inclusive=False
    )
    check_range("k_sphere", k_sphere, 0.0, None, low_inclusive=False)
    check_range("k_matrix", k_matrix, 0.0, None, low_inclusive=False)
    ratio = k_sphere / k_matrix
    previous = _solve(ratio, f, 1, lattice)
    change = 1.0
    order = 1
    while order + 2 <= max_order:
        order += 2
        value = _solve(ratio, f, order, lattice)
        change = abs(value - previous) / value
        previous = value
        if change < tolerance:
            break
    return MultipoleResult(
        k_eff_W_mK=previous * k_matrix,
        ratio_to_matrix=previous,
        order=order,
        change_from_previous_order=change,
        volume_fraction=f,
    )


__all__ = [
    "CLOSE_PACKED",
    "MultipoleResult",
    "cubic_lattice_sum",
    "cubic_multipole",
    "greengard_harmonic",
    "multipole_to_local",
    "simple_cubic_lattice_sum",
    "simple_cubic_multipole",
]
