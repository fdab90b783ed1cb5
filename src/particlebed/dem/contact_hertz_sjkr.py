"""Contact law ``hertz tangential history cohesion sjkr`` as in LIGGGHTS 3.8 (physics.md 2).

A contact law module provides ``parameters(...) -> np.ndarray`` and a numba function
``law(delta, reff, meff, area, vn, vtx, vty, vtz, shx, shy, shz, dt, p)`` returning
``(fn, ftx, fty, ftz, shx, shy, shz)``: the normal force along n (positive = repulsive,
cohesion included), the tangential force vector and the updated shear displacement. The
engine does geometry, kinematics and torques; swapping this module swaps the physics.
"""

from math import log, pi, sqrt

import numpy as np
from numba import njit

from particlebed.dem._numba import JIT

SQRT_5_6 = sqrt(5.0 / 6.0)


def parameters(
    youngs_Pa: float, poisson: float, restitution: float, friction: float, cohesion_J_m3: float
) -> np.ndarray:
    """[E*, G*, beta, mu, k_c] for two bodies of the same material (walls included)."""
    e_star = 1.0 / (2.0 * (1.0 - poisson**2) / youngs_Pa)
    g_star = 1.0 / (2.0 * 2.0 * (2.0 - poisson) * (1.0 + poisson) / youngs_Pa)
    beta = log(restitution) / sqrt(log(restitution) ** 2 + pi**2)
    return np.array([e_star, g_star, beta, friction, cohesion_J_m3])


@njit(**JIT)
def law(delta, reff, meff, area, vn, vtx, vty, vtz, shx, shy, shz, dt, p):
    e_star, g_star, beta, mu, kc = p[0], p[1], p[2], p[3], p[4]
    srd = sqrt(reff * delta)
    kn = 4.0 / 3.0 * e_star * srd
    sn = 2.0 * e_star * srd
    st = 8.0 * g_star * srd
    gn = -2.0 * SQRT_5_6 * beta * sqrt(sn * meff)
    gt = -2.0 * SQRT_5_6 * beta * sqrt(st * meff)
    fn_contact = kn * delta - gn * vn  # elastic + damping (vn < 0 when approaching)
    # tangential history spring with Coulomb cap on the elastic + damping normal force
    shx += vtx * dt
    shy += vty * dt
    shz += vtz * dt
    ftx = -st * shx
    fty = -st * shy
    ftz = -st * shz
    ft = sqrt(ftx * ftx + fty * fty + ftz * ftz)
    fmax = mu * abs(fn_contact)
    if ft > fmax:
        if ft > 0.0:
            scale = fmax / ft
            ftx *= scale
            fty *= scale
            ftz *= scale
            shx = -ftx / st
            shy = -fty / st
            shz = -ftz / st
    else:
        ftx -= gt * vtx
        fty -= gt * vty
        ftz -= gt * vtz
    return fn_contact - kc * area, ftx, fty, ftz, shx, shy, shz
