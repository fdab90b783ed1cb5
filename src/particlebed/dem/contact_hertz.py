"""Contact law ``hertz tangential history`` as in LIGGGHTS 3.8, without cohesion (physics.md 2).

Hertz normal spring with the viscoelastic dashpot whose restitution is the material's at every
impact speed, Mindlin tangential spring with history and a Coulomb cap, and the constant
directional rolling torque mu_r R* |F_n| (LIGGGHTS ``rolling_friction cdt``) when
``PackingConfig.rolling_friction`` > 0. The cohesion settings of the configuration are not
read. For cohesionless beds and as the normal model that ``hertz_sjkr`` adds its cohesion to.
The contact-law protocol is in :mod:`particlebed.dem.contact`.
"""

from math import log, pi, sqrt

import numpy as np
from numba import njit

from particlebed.dem._numba import JIT
from particlebed.dem.config import PackingConfig
from particlebed.dem.tangential_history import tangential_history
from particlebed.physics.solid import SolidMaterial

SQRT_5_6 = sqrt(5.0 / 6.0)

#: History floats per contact: the shear displacement vector, m.
HISTORY = 3
#: Returns the rolling-resistance torque (reads ``rolling_friction``).
ROLLING = True
#: No cohesion (``cohesion_a``, ``cohesion_b``, ``cohesion_rule``, ``wall_cohesion`` unread).
COHESION = False


def elastic_constants(config: PackingConfig, material: SolidMaterial) -> tuple[float, ...]:
    """(E*, G*, beta) of two bodies of the same material (walls included): the effective
    Young's and shear moduli at the DEM modulus E / softening, Pa, and the damping ratio
    beta = ln e / sqrt(ln^2 e + pi^2) of the restitution e."""
    youngs_Pa = material.youngs_modulus_Pa / config.softening
    poisson, restitution = material.poisson_ratio, material.restitution
    e_star = 1.0 / (2.0 * (1.0 - poisson**2) / youngs_Pa)
    g_star = 1.0 / (2.0 * 2.0 * (2.0 - poisson) * (1.0 + poisson) / youngs_Pa)
    beta = log(restitution) / sqrt(log(restitution) ** 2 + pi**2)
    return e_star, g_star, beta


def parameters(config: PackingConfig, material: SolidMaterial, wall: bool = False) -> np.ndarray:
    """[E* (Pa), G* (Pa), beta, mu, mu_r], the same for pairs and walls."""
    e_star, g_star, beta = elastic_constants(config, material)
    return np.array([e_star, g_star, beta, material.friction, config.rolling_friction])


@njit(**JIT)
def hertz_mindlin(
    delta, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist, row, dt, e_star, g_star, beta, mu
):
    """Normal force (elastic + damping, N) and tangential force vector (N) of a Hertz-Mindlin
    contact of overlap ``delta`` (m); updates the shear history ``hist[row]``."""
    srd = sqrt(reff * delta)
    kn = 4.0 / 3.0 * e_star * srd
    sn = 2.0 * e_star * srd
    st = 8.0 * g_star * srd
    gn = -2.0 * SQRT_5_6 * beta * sqrt(sn * meff)
    gt = -2.0 * SQRT_5_6 * beta * sqrt(st * meff)
    fn = kn * delta - gn * vn  # elastic + damping (vn < 0 when approaching)
    ftx, fty, ftz = tangential_history(
        hist, row, nx, ny, nz, vtx, vty, vtz, st, gt, mu * abs(fn), dt
    )
    return fn, ftx, fty, ftz


@njit(**JIT)
def law(delta, dist, dist2, ri, rj, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist, row, dt, p):
    """Hertz-Mindlin forces and the rolling torque (protocol: ``dem/contact.py``)."""
    fn, ftx, fty, ftz = hertz_mindlin(
        delta, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist, row, dt, p[0], p[1], p[2], p[3]
    )
    return fn, ftx, fty, ftz, p[4] * reff * abs(fn)
