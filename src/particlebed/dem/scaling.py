"""Time step and stiffness scaling for the DEM (physics.md section 2)."""

from math import pi, sqrt


def rayleigh_time(radius_m: float, density_kg_m3: float, youngs_Pa: float, poisson: float) -> float:
    """Rayleigh time t_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), s; G = E / (2 (1 + nu))."""
    shear = youngs_Pa / (2.0 * (1.0 + poisson))
    return pi * radius_m * sqrt(density_kg_m3 / shear) / (0.1631 * poisson + 0.8766)


#: Exponents of the cohesion rescaling k_c(E_dem) = k_c(E) (E_dem/E)^x.
COHESION_RULES = {
    "energy": 0.8,  # keeps the SJKR adhesion energy (well depth)
    "force": 2.0 / 3.0,  # keeps the SJKR pull-off force
    "overlap": 1.0,  # keeps delta / D
    "none": 0.0,
}


def cohesion_energy_density(
    diameter_m: float,
    a: float = 0.25,
    b: float = 2.0,
    softening: float = 1.0,
    rule: str = "energy",
) -> float:
    """SJKR cohesion energy density k_c = a D^-b (1/softening)^x, J/m^3 (D in m).

    ``softening`` s divides the Young's modulus used in the DEM (E_dem = E / s). The exponent x
    follows ``rule`` (:data:`COHESION_RULES`): with Hertz + SJKR the pull-off force scales as
    k_c^3 R*^2 / E*^2 (kept by x = 2/3) and the adhesion energy of the well as k_c^(5/2)/E*^2
    (kept by x = 4/5).
    """
    return a * diameter_m ** (-b) * (1.0 / softening) ** COHESION_RULES[rule]
