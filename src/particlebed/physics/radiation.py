"""Radiative conductivity of a bed of opaque particles."""

from particlebed.physics.constants import STEFAN_BOLTZMANN_W_m2K4


def radiative_conductivity(temperature_K: float, diameter_m: float, emissivity: float) -> float:
    """k_r = 4 sigma T^3 D / (2/eps - 1), W/m K.

    Paper Eq. 9 with the particle diameter that its units require (physics.md section 4);
    the solid-to-solid exchange model of Kunii & Smith / Breitbach & Barthels for opaque
    particles smaller than about 600 um.
    """
    return 4.0 * STEFAN_BOLTZMANN_W_m2K4 * temperature_K**3 * diameter_m / (2.0 / emissivity - 1.0)
