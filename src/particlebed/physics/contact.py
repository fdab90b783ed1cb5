"""Contact mechanics of two elastic spheres: effective radius / modulus and JKR contact radius."""

from math import pi, sqrt

import numpy as np


def effective_radius(radius_1_m: float, radius_2_m: float = np.inf) -> float:
    """R* = R1 R2 / (R1 + R2), m; a wall (R2 = inf) gives R1."""
    if np.isinf(radius_2_m):
        return radius_1_m
    return radius_1_m * radius_2_m / (radius_1_m + radius_2_m)


def effective_modulus(
    youngs_1_Pa: float, poisson_1: float, youngs_2_Pa: float | None = None, poisson_2: float = 0.0
) -> float:
    """E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2), Pa. Without a second body, the pair is
    identical (E2 = E1, nu2 = nu1)."""
    if youngs_2_Pa is None:
        youngs_2_Pa, poisson_2 = youngs_1_Pa, poisson_1
    return 1.0 / ((1 - poisson_1**2) / youngs_1_Pa + (1 - poisson_2**2) / youngs_2_Pa)


def jkr_contact_radius(
    effective_radius_m: float | np.ndarray,
    effective_modulus_Pa: float,
    work_of_adhesion_J_m2: float,
    load_N: float | np.ndarray = 0.0,
) -> float | np.ndarray:
    """JKR contact radius a, m (Johnson, Kendall & Roberts 1971).

    a^3 = 3 R* / (4 E*) [F + 3 pi w R* + sqrt(6 pi w R* F + (3 pi w R*)^2)]

    with F the compressive load (N; negative for tension down to the pull-off load
    -3/2 pi w R*). At zero load a0^3 = 9 pi w R*^2 / (2 E*).
    """
    r = np.asarray(effective_radius_m, float)
    f = np.asarray(load_N, float)
    c = 3.0 * pi * work_of_adhesion_J_m2 * r
    disc = np.maximum(2.0 * c * f + c**2, 0.0)  # 6 pi w R F + (3 pi w R)^2
    a3 = 3.0 * r / (4.0 * effective_modulus_Pa) * (f + c + np.sqrt(disc))
    a = np.cbrt(np.maximum(a3, 0.0))
    return float(a) if np.ndim(a) == 0 else a


def jkr_pull_off_force(effective_radius_m: float, work_of_adhesion_J_m2: float) -> float:
    """JKR pull-off force 3/2 pi w R*, N."""
    return 1.5 * pi * work_of_adhesion_J_m2 * effective_radius_m


def centre_distance_for_neck(radius_1_m: float, radius_2_m: float, neck_radius_m: float) -> float:
    """Centre distance at which two spheres of radii R1, R2 intersect on a circle of radius a, m.

    Pure geometry: d = sqrt(R1^2 - a^2) + sqrt(R2^2 - a^2). Used to build solid necks of the
    JKR radius in the conduction geometry.
    """
    return sqrt(radius_1_m**2 - neck_radius_m**2) + sqrt(radius_2_m**2 - neck_radius_m**2)
