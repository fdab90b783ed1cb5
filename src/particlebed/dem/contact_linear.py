"""Contact law ``hooke tangential history`` as in LIGGGHTS 3.8: a linear spring-dashpot.

Normal force k_n delta + gamma_n v_approach with LIGGGHTS' ``normal_model_hooke.h``
constants: k_n = 16/15 sqrt(R*) E* (15 m* V^2 / (16 sqrt(R*) E*))^(1/5), the stiffness that
gives Hertz's largest overlap at the impact speed V, and gamma_n = -2 beta sqrt(m* k_n)
(kg/s; = sqrt(4 m* k_n / (1 + (pi / ln e)^2)) as LIGGGHTS writes it), with which every impact
has exactly the restitution e and lasts t_c = pi / sqrt(k_n / m* - gamma_n^2 / (4 m*^2)).
Tangential spring k_t = k_n and dashpot gamma_t = gamma_n with history and a Coulomb cap. No
cohesion and no rolling friction (``rolling_friction`` > 0 is refused).

V, LIGGGHTS' ``characteristicVelocity``, is the fastest expected impact: a sphere that enters
at the inflow speed and falls from the insertion plane to the floor,
sqrt(v_in^2 + 2 g box_D[2] D) (:func:`characteristic_velocity`).

For checks against closed forms and as a cheap second opinion on a bed's structure. The
stiffness needs ``x ** 0.2`` per contact (libm's ``pow``): its pours are the same on CPUs
that share glibc's code path (all with AVX2 and FMA), as a shaken pour (dem/_numba.py). The
contact-law protocol is in :mod:`particlebed.dem.contact`.
"""

from math import sqrt

import numpy as np
from numba import njit

from particlebed.dem._numba import JIT
from particlebed.dem.config import PackingConfig
from particlebed.dem.contact_hertz import elastic_constants
from particlebed.dem.tangential_history import tangential_history
from particlebed.errors import ParameterError
from particlebed.physics.solid import SolidMaterial

#: History floats per contact: the shear displacement vector, m.
HISTORY = 3
#: No rolling-resistance torque: ``rolling_friction`` > 0 is refused.
ROLLING = False
#: No cohesion (``cohesion_a``, ``cohesion_b``, ``cohesion_rule``, ``wall_cohesion`` unread).
COHESION = False


def characteristic_velocity(config: PackingConfig) -> float:
    """V = sqrt(v_in^2 + 2 g box_D[2] D), m/s: the speed of a sphere that enters at the inflow
    speed and falls to the floor, the fastest impact the stiffness is matched to Hertz at."""
    c = config
    return sqrt(c.inflow_speed_m_s**2 + 2.0 * c.gravity_m_s2 * c.box_D[2] * c.diameter_m)


def parameters(config: PackingConfig, material: SolidMaterial, wall: bool = False) -> np.ndarray:
    """[E* (Pa), beta, mu, V (m/s)], the same for pairs and walls."""
    v_char = characteristic_velocity(config)
    if v_char <= 0.0:
        raise ParameterError(
            "inflow_speed_m_s",
            config.inflow_speed_m_s,
            "> 0 or gravity_m_s2 > 0 with contact_law linear (its stiffness is Hertz's at "
            "the impact speed)",
        )
    e_star, _, beta = elastic_constants(config, material)
    return np.array([e_star, beta, material.friction, v_char])


@njit(**JIT)
def law(delta, dist, dist2, ri, rj, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist, row, dt, p):
    """Linear spring-dashpot forces, no rolling torque (protocol: ``dem/contact.py``)."""
    e_star, beta, mu, v_char = p[0], p[1], p[2], p[3]
    sr = sqrt(reff)
    kn = 16.0 / 15.0 * sr * e_star * (15.0 * meff * v_char * v_char / (16.0 * sr * e_star)) ** 0.2
    gn = -2.0 * beta * sqrt(meff * kn)
    fn = kn * delta - gn * vn  # elastic + damping (vn < 0 when approaching)
    ftx, fty, ftz = tangential_history(
        hist, row, nx, ny, nz, vtx, vty, vtz, kn, gn, mu * abs(fn), dt
    )
    return fn, ftx, fty, ftz, 0.0
