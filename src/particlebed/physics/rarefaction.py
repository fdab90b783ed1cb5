"""Heat conduction through a rarefied gas: the gas models of the conduction solver and the
closed-form references they are checked against.

Two gas models (``GAS_MODELS``, as objects in ``physics/gas_models.py``):

``"knudsen"`` (default)
    Every gas point conducts with the Knudsen-reduced conductivity

        k_g,eff = k_g / (1 + 2 g / l)            (Kaganer's form for porous media)

    where g = k_g R_K is the temperature-jump distance that the paper's Kapitza resistance
    (Eq. 6) implies and l a local pore size, and the solid-gas interfaces carry *no* extra
    jump (it is already inside the reduced conductivity: counting it again would count the
    same wall collisions twice). Across a parallel gap of width delta, l = delta everywhere and
    the conductance per area is k_g / (delta + 2 g) exactly - the Sherman-Lees interpolation,
    right in the continuum limit, in the slip regime and (to a few per cent against kinetic
    theory) in free-molecular flow, where it tends to k_g / (2 g), proportional to P.
    Heat carried *along* a pore (which never crosses an interface) is suppressed as P -> 0
    too, which the jump model cannot do.

``"jump"``
    The paper's model: bulk k_g in every gas element and the Kapitza resistance R_K on every
    gas-solid interface (the slip-regime model). Across a parallel gap also k_g / (delta + 2g),
    but heat that runs through connected pore space keeps the continuum k_g at any pressure.

The local pore size used by the solver is l(x) = d_1(x) + d_2(x), the sum of the distances
from x to the two nearest solid surfaces (``conduction/pore_size.py``): the width of the gas
layer through x. It equals delta in a parallel gap, the local gap width h(r) between two
nearly touching spheres (to leading order in h / R), and r2 - r1 between concentric surfaces.
"""

from math import log

from particlebed.physics.gas_models import (  # noqa: F401 - the registry, re-exported
    DEFAULT_GAS_MODEL,
    GAS_MODELS,
    get_gas_model,
)


def check_gas_model(name: str) -> str:
    """Return ``name`` if it is a registered gas model (``physics/gas_models.py``), else raise
    a one-line ParameterError."""
    get_gas_model(name)
    return name


def knudsen_factor(pore_size_m: float, jump_distance_m: float) -> float:
    """k_g,eff / k_g = 1 / (1 + 2 g / l) for a pore of size ``pore_size_m`` (m) and the jump
    distance ``jump_distance_m`` (m). Dimensionless, in (0, 1]."""
    return pore_size_m / (pore_size_m + 2.0 * jump_distance_m)


def parallel_plate_conductance(
    gas_conductivity_W_mK: float, gap_m: float, jump_distance_m: float
) -> float:
    """Heat transfer coefficient across a parallel gas gap, W/m^2 K: k_g / (delta + 2 g).

    The temperature-jump (slip) solution, which the Sherman-Lees interpolation between the
    continuum (k_g / delta) and free-molecular (k_g / 2 g) limits reproduces at every Knudsen
    number; both gas models must give it exactly."""
    return gas_conductivity_W_mK / (gap_m + 2.0 * jump_distance_m)


def slip_cylinder_conductance(
    gas_conductivity_W_mK: float,
    inner_radius_m: float,
    outer_radius_m: float,
    jump_distance_m: float,
) -> float:
    """Heat flow per unit length and kelvin between concentric cylinders, W/m K, in the
    first-order temperature-jump (slip) solution for a gas between a wire of radius r1 and a
    coaxial cylinder of radius r2: continuum conduction with a jump g at each wall,

        Q' / dT = 2 pi k_g / (ln(r2/r1) + g / r1 + g / r2).

    Exact in the continuum and slip regimes. Lees & Liu's four-moment solution (Phys. Fluids 5
    (1962) 1137) has this form with their jump coefficient, and measurements on concentric
    cylinders agree with it within about 2.5 % over 0.02 < Kn < 50 (physics.md section 3).
    In free-molecular flow it is not exact: as g -> infinity it tends to
    2 pi k_g / (g (1/r1 + 1/r2)), which for a thin wire (r2 >> r1) is 2 / (2 - alpha) times
    the kinetic value (:func:`free_molecular_cylinder_conductance`); for r2 -> r1 (parallel
    plates) the two agree.
    """
    from math import pi

    r1, r2, g = inner_radius_m, outer_radius_m, jump_distance_m
    return 2.0 * pi * gas_conductivity_W_mK / (log(r2 / r1) + g / r1 + g / r2)


def free_molecular_cylinder_conductance(
    pressure_Pa: float,
    temperature_K: float,
    molar_mass_kg_mol: float,
    gamma: float,
    accommodation: float,
    inner_radius_m: float,
    outer_radius_m: float,
) -> float:
    """Heat flow per unit length and kelvin between concentric cylinders in free-molecular
    flow (Kn -> infinity), W/m K, from kinetic theory (Knudsen; Springer, Adv. Heat Transfer 7
    (1971) 163, Eq. for coaxial cylinders):

        Q' / dT = 2 pi r1 alpha_eff (gamma + 1) / (2 (gamma - 1)) P sqrt(k_B / (2 pi m T))

    with alpha_eff = 1 / (1 / alpha + (r1 / r2) (1 / alpha - 1)) for the same accommodation
    alpha on both walls (a molecule leaving the outer wall misses the wire with probability
    1 - r1/r2). Exact in that limit for any radius ratio; the slip solutions are checked
    against it (tests/test_gas_model.py)."""
    from math import pi, sqrt

    from particlebed.physics.constants import BOLTZMANN_J_K, AVOGADRO_mol

    m = molar_mass_kg_mol / AVOGADRO_mol
    r1, r2, a = inner_radius_m, outer_radius_m, accommodation
    a_eff = 1.0 / (1.0 / a + (r1 / r2) * (1.0 / a - 1.0))
    flux = (gamma + 1.0) / (2.0 * (gamma - 1.0)) * pressure_Pa
    return 2.0 * pi * r1 * a_eff * flux * sqrt(BOLTZMANN_J_K / (2.0 * pi * m * temperature_K))


def knudsen_cylinder_conductance(
    gas_conductivity_W_mK: float,
    inner_radius_m: float,
    outer_radius_m: float,
    jump_distance_m: float,
) -> float:
    """The ``"knudsen"`` model's heat flow per length and kelvin between concentric cylinders,
    W/m K: the pore size is r2 - r1 everywhere, so the gas is uniform with
    k_g / (1 + 2 g / (r2 - r1)) and Q' / dT = 2 pi k_g,eff / ln(r2 / r1)."""
    from math import pi

    r1, r2 = inner_radius_m, outer_radius_m
    keff = gas_conductivity_W_mK * knudsen_factor(r2 - r1, jump_distance_m)
    return 2.0 * pi * keff / log(r2 / r1)
