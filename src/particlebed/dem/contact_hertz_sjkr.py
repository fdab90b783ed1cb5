"""Contact law ``hertz tangential history cohesion sjkr`` as in LIGGGHTS 3.8 (physics.md 2).

The default law: :mod:`particlebed.dem.contact_hertz` (Hertz-Mindlin, rolling torque) with the
simplified JKR cohesion -k_c A of LIGGGHTS' ``cohesion_model_sjkr.h``, A the area of the circle
where the two spheres (or the sphere and the wall) intersect; k_c from ``cohesion_a``,
``cohesion_b`` and ``cohesion_rule`` (:func:`particlebed.dem.scaling.cohesion_energy_density`),
0 at walls without ``wall_cohesion``. The contact-law protocol is in
:mod:`particlebed.dem.contact`.
"""

from math import pi

import numpy as np
from numba import njit

from particlebed.dem._numba import JIT
from particlebed.dem.config import PackingConfig
from particlebed.dem.contact_hertz import elastic_constants, hertz_mindlin
from particlebed.dem.scaling import cohesion_energy_density
from particlebed.physics.solid import SolidMaterial

#: History floats per contact: the shear displacement vector, m.
HISTORY = 3
#: Returns the rolling-resistance torque (reads ``rolling_friction``).
ROLLING = True
#: Cohesive: reads ``cohesion_a``, ``cohesion_b``, ``cohesion_rule`` and ``wall_cohesion``.
COHESION = True


def parameters(config: PackingConfig, material: SolidMaterial, wall: bool = False) -> np.ndarray:
    """[E* (Pa), G* (Pa), beta, mu, k_c (J/m^3), mu_r] for pairs, or for walls (``wall``:
    k_c = 0 without ``wall_cohesion``)."""
    c = config
    e_star, g_star, beta = elastic_constants(c, material)
    kc = 0.0
    if c.wall_cohesion or not wall:
        kc = cohesion_energy_density(
            c.diameter_m, c.cohesion_a, c.cohesion_b, c.softening, c.cohesion_rule
        )
    return np.array([e_star, g_star, beta, material.friction, kc, c.rolling_friction])


@njit(**JIT)
def contact_area(dist, dist2, ri, rj):
    """Area of the circle where two spheres of radii ri, rj at centre distance ``dist`` (m;
    ``dist2`` its square) intersect, or a sphere and a plane (``rj`` = 0) at distance
    ``dist``, m^2."""
    if rj == 0.0:
        return pi * (ri * ri - dist2)
    r = dist
    return -pi / 4.0 * (r - ri - rj) * (r + ri - rj) * (r - ri + rj) * (r + ri + rj) / dist2


@njit(**JIT)
def law(delta, dist, dist2, ri, rj, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist, row, dt, p):
    """Hertz-Mindlin forces less k_c A, and the rolling torque (protocol: ``dem/contact.py``)."""
    fn, ftx, fty, ftz = hertz_mindlin(
        delta, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist, row, dt, p[0], p[1], p[2], p[3]
    )
    fn = fn - p[4] * contact_area(dist, dist2, ri, rj)
    return fn, ftx, fty, ftz, p[5] * reff * abs(fn)
