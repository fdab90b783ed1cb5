"""Pair conductances of the thermal network: neck, gas film, spreading and the sphere's body.

One node per sphere (its temperature is that of its centre), one conductance per neighbour
pair (i, j), W/K. Every piece is a closed form or a derived table; nothing is fitted to the FEM.

Neck (solid contact)
    Two spheres in contact touch on the zero-load JKR circle of radius a at the *real* modulus
    (``physics/contact.py``; contacts are pairs closer than 1e-3 D, as in the conduction cube).
    Each half-space has the constriction resistance 1/(4 k_s a) of an isothermal disk (Holm;
    Carslaw & Jaeger), so the neck alone conducts 2 k_s a (Batchelor & O'Brien 1977: an SC
    array in vacuum then has k = k_s a / R). Unequal radii change a through R*, not the form.

Gas film and spreading (the near-contact, "inner" problem)
    Heat crosses the gas between the two surfaces along the pair axis at every radius r from
    the axis with the parallel-gap conductance per area k_g / (h(r) + 2 g), where h(r) is the
    local gap (delta + R_i - sqrt(R_i^2 - r^2) + R_j - sqrt(R_j^2 - r^2), delta the surface gap,
    zero for a contact) and g the temperature-jump distance
    (``physics.gas.gas_interface(...).jump_distance_m``). Both gas models of the FEM give this
    per-area conductance across a parallel gap exactly (``physics/rarefaction.py``), so the
    network is the same for both. The film is integrated from the neck out to the cut-off radius
    r_c (``api.pair_geometry`` from ``solver.face_radii``: the radius of equal area of the
    pair's radical Voronoi face, clipped to the smaller radius). The plain film integral
    overstates the pair by 15-85 % for silica in N2, because near the contact the solid, not
    the gas, limits the flux (the flux must spread from a small spot into the sphere). The
    exact answer of that problem - two half-spaces, the parabolic film h = delta + r^2 / R_eq
    and the neck, solved by collocation in ``network/inner.py`` - is tabulated once as
    eta = F / F_reg and applied here:

        H_inner = eta * [2 k_s a + pi k_g R_eq ln((r_c^2 + R_eq (2 g + delta) + L^2)
                                                  / (a^2 + R_eq (2 g + delta) + L^2))],

    L = R_eq k_g / k_s. The difference between the exact lens gap and its parabola (large r,
    where the film, not the solid, limits) is added as a film integral (:func:`outer_film`).

Sphere body
    The half-spaces stand for spheres of finite size: the sphere's interior Neumann function
    (source y on the surface, uniform sink) is
    (1/(4 pi k_s)) [2/|x - y| + (1/R) ln(2R / (R - x.y/R + |x - y|))]; its first term is the
    half-space kernel, the second the finite-sphere correction. For a sphere carrying the heat
    from a contact to the opposite one it adds, per contact,

        S = (1 / (4 pi k_s R)) [ln(R / r_e) + 1/2],

    with r_e the contact's effective radius (ln r_e = <ln|x - x'|> - ln 4 + 3/2 over two draws
    of the contact's flux distribution; r_e = a for an isothermal disk, whose double average is
    ln a + ln 4 - 3/2). Derivation in docs/network.md; it is exact for chains and for the
    simple-cubic lattice (contacts opposite each other) and an approximation for contacts at
    other angles. It is in series: H = 1 / (1 / H_inner + S_i + S_j).

Sphere and wall
    An isothermal plane wall (a plate conducting much better than the bed) is a mirror plane:
    a sphere at the gap delta from it, with its image across it, is a pair of equal spheres
    at the gap 2 delta whose radical plane is the wall and stays at the wall's temperature by
    symmetry. The sphere-wall conductance is twice that pair's (:func:`wall_conductances`):
    the neck 4 k_s a (one half-space, Holm), the film to the plane delta + R - sqrt(R^2 - r^2)
    with the spreading of the same inner problem (R_eq = R, its image's film halved), the
    sphere's body once, the gas matrix over the sphere's face on the wall. The jump distance
    of the image pair is 2 g, so that the film to the wall has a jump at the wall as well as
    at the sphere, k_g / (h + 2 g), as between two spheres. The neck is the zero-load JKR
    circle of a sphere on a plane, R* = R (2^(2/3) times a sphere pair's).

Radiation is not a pair conductance here: k_r (``physics/radiation.py``) is added to k_eff.
"""

import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from particlebed.physics.gas_models import GasModel

#: Gauss-Legendre nodes of the outer-film correction (its integrand is smooth on [a, r_c]; 12
#: nodes in float32 match quad to 1e-4 of the whole film).
OUTER_NODES = 12
#: Coefficient C of the gas-matrix conductance C k_g,eff A_face / d (docs/network.md: fitted
#: once, to the exact multipole solution of the simple-cubic array at f = 0.5,
#: k_s / k_g = 100; shown against the other multipole cases and the FEM).
MATRIX_COEFFICIENT = 0.85


@dataclass(frozen=True)
class PairGeometry:
    """Condition-independent geometry of the neighbour pairs (SI units).

    ``i``, ``j``: sphere indices (i < j); ``radius_i_m``, ``radius_j_m``; ``gap_m``: surface gap
    (0 for a contact); ``contact``: touching pairs (gap below the contact tolerance);
    ``neck_radius_m``: JKR neck radius (0 without contact); ``cutoff_radius_m``: r_c, where the
    pair's film ends; ``offset_m``: x_j - x_i (N x 3); ``face_area_m2``: area of the pair's
    radical Voronoi face (0: not Voronoi neighbours, no gas); ``porosity``: mean porosity of
    the two spheres' Voronoi cells (clipped to 0.2..0.9 where a cell is open);
    ``sphere_porosity``: each sphere's (None where not known)."""

    i: np.ndarray
    j: np.ndarray
    radius_i_m: np.ndarray
    radius_j_m: np.ndarray
    gap_m: np.ndarray
    contact: np.ndarray
    neck_radius_m: np.ndarray
    cutoff_radius_m: np.ndarray
    offset_m: np.ndarray
    face_area_m2: np.ndarray
    porosity: np.ndarray
    sphere_porosity: np.ndarray | None = None

    @property
    def distance_m(self) -> np.ndarray:
        """Centre distance |x_j - x_i|, m."""
        return np.linalg.norm(self.offset_m, axis=1)

    @property
    def n_pairs(self) -> int:
        """Number of pairs."""
        return int(self.i.size)

    @property
    def equivalent_radius_m(self) -> np.ndarray:
        """R_eq = 2 R_i R_j / (R_i + R_j), m: the film is h = delta + r^2 / R_eq near the axis."""
        return 2.0 * self.radius_i_m * self.radius_j_m / (self.radius_i_m + self.radius_j_m)


@dataclass(frozen=True)
class PairConductances:
    """Conductances of every pair at one condition, W/K: ``total`` = the network's, and its
    parts (``neck``: 2 k_s a alone; ``gas``: the film part of the inner problem plus the outer
    film; ``half_space``: neck and film with the spreading; ``body_resistance_K_W``: S_i + S_j;
    ``matrix``: the gas-matrix conductance, in parallel)."""

    total_W_K: np.ndarray
    matrix_W_K: np.ndarray
    neck_W_K: np.ndarray
    gas_W_K: np.ndarray
    half_space_W_K: np.ndarray
    body_resistance_K_W: np.ndarray


def neck_conductance(solid_conductivity_W_mK: float, neck_radius_m: np.ndarray) -> np.ndarray:
    """Holm's constriction of two half-spaces through an isothermal disk of radius a: 2 k_s a,
    W/K (1/(4 k_s a) on each side)."""
    return 2.0 * solid_conductivity_W_mK * np.asarray(neck_radius_m, float)


def film_integral(
    gas_conductivity_W_mK: float,
    jump_distance_m: float,
    gap_m: np.ndarray,
    equivalent_radius_m: np.ndarray,
    inner_m: np.ndarray,
    outer_m: np.ndarray,
) -> np.ndarray:
    """The parabolic film without spreading, W/K: the integral of 2 pi r k_g / (delta + r^2/R_eq
    + 2 g) from ``inner_m`` to ``outer_m`` = pi k_g R_eq ln((r_c^2 + R_eq (delta + 2 g)) /
    (a^2 + R_eq (delta + 2 g)))."""
    reff = np.asarray(equivalent_radius_m, float)
    c = reff * (np.asarray(gap_m, float) + 2.0 * jump_distance_m)
    return (
        np.pi
        * gas_conductivity_W_mK
        * reff
        * np.log((np.asarray(outer_m) ** 2 + c) / (np.asarray(inner_m) ** 2 + c))
    )


def lens_gap(r_m: np.ndarray, radius_i_m, radius_j_m, gap_m) -> np.ndarray:
    """Gap between two spheres along a line parallel to their axis at distance r, m:
    delta + R_i - sqrt(R_i^2 - r^2) + R_j - sqrt(R_j^2 - r^2) (r <= min(R_i, R_j))."""
    ri, rj = np.asarray(radius_i_m), np.asarray(radius_j_m)
    r2 = np.asarray(r_m) ** 2
    return (
        np.asarray(gap_m)
        + ri
        - np.sqrt(np.maximum(ri**2 - r2, 0.0))
        + rj
        - np.sqrt(np.maximum(rj**2 - r2, 0.0))
    )


def midplane_pore_size(r_m: np.ndarray, geometry: PairGeometry) -> np.ndarray:
    """Pore size l = d_1 + d_2 of the Knudsen gas model (``physics/rarefaction.py``) at the
    point of the pair's radical plane at distance r from the axis, m: sqrt(r^2 + s_i^2) - R_i +
    sqrt(r^2 + s_j^2) - R_j (s_i, s_j: distances of the plane from the centres; third spheres
    ignored). Near the axis it is the gap h(r); at r ~ R it is shorter (the nearest surface
    is no longer along the axis: 0.83 R against h = 2 R at r = R for touching spheres)."""
    ri, rj = geometry.radius_i_m[:, None], geometry.radius_j_m[:, None]
    # the film's geometry: touching spheres meet at a point (gap 0), as in lens_gap, so that
    # l = h near the axis (the overlap of a neck, a^2 / R, would make l -> 0 at r = a)
    d = ri + rj + geometry.gap_m[:, None]
    si = (d**2 + ri**2 - rj**2) / (2.0 * d)
    r2 = np.asarray(r_m) ** 2
    return np.sqrt(r2 + si**2) - ri + np.sqrt(r2 + (d - si) ** 2) - rj


def outer_film(
    gas_conductivity_W_mK: float,
    jump_distance_m: float,
    geometry: PairGeometry,
    gas_model: "str | GasModel" = "knudsen",
) -> np.ndarray:
    """The film of the exact lens gap minus that of its parabola, W/K: the integral over
    [a, r_c] of 2 pi r [k_g,tube(r) - k_g / (delta + r^2 / R_eq + 2 g)], by Gauss-Legendre
    (:data:`OUTER_NODES`). The tube at r conducts k_g / (h(r) (1 + 2 g / l(r))) per area with
    the Knudsen model (its factor at the tube's mid-plane point, :func:`midplane_pore_size`)
    and k_g / (h(r) + 2 g) with the jump model (a jump at each end); both are k_g / (h + 2 g)
    where h << R. Where it matters (r ~ R) the film, not the solid, limits the flux, so it is
    added without the spreading correction."""
    from particlebed.physics.gas_models import get_gas_model

    model = get_gas_model(gas_model)
    rw, h, pore, parab0 = _outer_nodes(geometry)
    g = np.float32(jump_distance_m)
    g_gap = np.float32(model.gap_jump_distance(jump_distance_m))  # the inner film's law
    exact = model.film_length(h, pore, g)
    integrand = rw * (1.0 / exact - 1.0 / (parab0 + 2.0 * g_gap))
    return gas_conductivity_W_mK * integrand.sum(axis=1, dtype=np.float64)


#: The condition-independent nodes of :func:`outer_film` per live geometry (float32,
#: pairs x OUTER_NODES each: about 200 bytes per pair); an entry goes with its geometry
#: (weak reference), so a bed's sphere pairs and its wall pairs are cached side by side.
_OUTER_CACHE: dict[int, tuple] = {}


def _outer_nodes(geometry: PairGeometry):
    """Gauss-Legendre nodes on [a, r_c] of every pair: weights 2 pi r w (b - a)/2, the lens gap
    h(r), the mid-plane pore size l(r) and the parabola delta + r^2/R_eq (float32)."""
    key = id(geometry)
    hit = _OUTER_CACHE.get(key)
    if hit is not None and hit[0]() is geometry:
        return hit[1]
    t, w = np.polynomial.legendre.leggauss(OUTER_NODES)
    a = geometry.neck_radius_m[:, None]
    b = geometry.cutoff_radius_m[:, None]
    # r = a + (b - a)(1 - (1 - u)^2): nodes gather at r_c, where sqrt(R^2 - r^2) has its
    # square-root end point when r_c = R (plain Gauss-Legendre converged there only slowly)
    u = 0.5 * (t[None, :] + 1.0)
    r = a + (b - a) * (1.0 - (1.0 - u) ** 2)
    jac = 2.0 * (b - a) * (1.0 - u)
    ri, rj = geometry.radius_i_m[:, None], geometry.radius_j_m[:, None]
    gap = geometry.gap_m[:, None]
    h = lens_gap(r, ri, rj, gap)
    pore = np.maximum(midplane_pore_size(r, geometry), 1e-30)
    parab = gap + r**2 / geometry.equivalent_radius_m[:, None]
    rw = 2.0 * np.pi * r * 0.5 * w[None, :] * jac
    nodes = tuple(v.astype(np.float32) for v in (rw, h, pore, parab))
    _OUTER_CACHE[key] = (weakref.ref(geometry), nodes)
    weakref.finalize(geometry, _OUTER_CACHE.pop, key, None)
    return nodes


def wall_conductances(
    image_geometry: PairGeometry,
    solid_conductivity_W_mK: float,
    gas_conductivity_W_mK: float,
    jump_distance_m: float,
    matrix_coefficient: float = MATRIX_COEFFICIENT,
    gas_model: "str | GasModel" = "knudsen",
) -> np.ndarray:
    """Sphere-wall conductances, W/K, of spheres next to an isothermal plane wall, given as the
    pairs with their mirror images (``image_geometry``: gap 2 delta, R_i = R_j, the JKR neck
    of a sphere on a plane; ``network.api.wall_pairs``): twice the image pair's conductance
    with the jump distance 2 g (module docstring, "Sphere and wall")."""
    pc = pair_conductances(
        image_geometry,
        solid_conductivity_W_mK,
        gas_conductivity_W_mK,
        2.0 * float(jump_distance_m),
        matrix_coefficient,
        gas_model,
    )
    return 2.0 * pc.total_W_K


def body_resistance(
    solid_conductivity_W_mK: float, radius_m: np.ndarray, effective_radius_m: np.ndarray
) -> np.ndarray:
    """Finite-sphere correction S = (ln(R / r_e) + 1/2) / (4 pi k_s R), K/W, of one sphere at one
    contact of effective radius r_e (module docstring; docs/network.md derives it from the
    sphere's Neumann function)."""
    r = np.asarray(radius_m, float)
    re = np.clip(np.asarray(effective_radius_m, float), 1e-12 * r, r)
    return (np.log(r / re) + 0.5) / (4.0 * np.pi * solid_conductivity_W_mK * r)


#: ln 4 - 3/2: <ln |x - x'|> - ln a for two draws from an isothermal disk's flux (Monte Carlo
#: and tests/test_network.py).
DISK_LOG_MEAN = float(np.log(4.0) - 1.5)


def matrix_conductance(
    gas_conductivity_W_mK: float,
    jump_distance_m: float,
    geometry: PairGeometry,
    coefficient: float = MATRIX_COEFFICIENT,
    gas_model: "str | GasModel" = "knudsen",
) -> np.ndarray:
    """Gas-matrix conductance C k_g / (1 + 2 g / l) A_face / d, W/K.

    The film above is a flux-tube model: heat in the gas is held to lines parallel to the
    pair axis, a constraint that can only lower the conductance (adiabatic tube walls), and
    the exact solution of the simple-cubic array shows how much: the network without this term
    is 0.7-0.85 k_g low over f = 0.3-0.5 and k_s / k_g = 10-100 (docs/network.md). A uniform
    gas of conductivity C k_g filling the bed adds exactly A_face / d per pair on its Voronoi
    (two-point flux) discretisation, for any packing; C = 1 is the dilute limit (spheres
    vanishing, k -> k_g). The Knudsen factor l / (l + 2 g) uses the pair's pore size
    l = 2 V_pore / S = (1/3) (R_i + R_j) eps / (1 - eps), eps the porosity of the two spheres'
    Voronoi cells (``PairGeometry.porosity``): the width of the slit of the same volume per
    surface (a slit of width delta has V / S = delta / 2), for which k_g / (1 + 2 g / delta)
    is exact and which the FEM's local pore size l = d_1 + d_2 equals (the hydraulic diameter
    4 V / S, used before, is twice that and suppressed the matrix too little in thin gas:
    docs/network.md, "Matrix pore size"). The factor is the gas model's
    ``matrix_factor``, the same for both built-in models (a gas path through the pores
    crosses two interfaces in the jump model too)."""
    from particlebed.physics.gas_models import get_gas_model

    eps = geometry.porosity
    pore = (geometry.radius_i_m + geometry.radius_j_m) * eps / (3.0 * (1.0 - eps))
    return (
        coefficient
        * gas_conductivity_W_mK
        * get_gas_model(gas_model).matrix_factor(pore, jump_distance_m)
        * geometry.face_area_m2
        / geometry.distance_m
    )


def pair_conductances(
    geometry: PairGeometry,
    solid_conductivity_W_mK: float,
    gas_conductivity_W_mK: float,
    jump_distance_m: float,
    matrix_coefficient: float = MATRIX_COEFFICIENT,
    gas_model: "str | GasModel" = "knudsen",
) -> PairConductances:
    """Every pair's conductance at one condition (module docstring), W/K.

    ``gas_conductivity_W_mK`` = 0 is vacuum (solid only: the neck with its body resistance).
    ``matrix_coefficient``: C of :func:`matrix_conductance` (0 switches it off);
    ``gas_model``: a :class:`~particlebed.physics.gas_models.GasModel` or its name ("knudsen"
    or "jump", which differ only in the outer film, :func:`outer_film`)."""
    from particlebed.network.inner import inner_eta
    from particlebed.physics.gas_models import get_gas_model

    ks, kg, g = float(solid_conductivity_W_mK), float(gas_conductivity_W_mK), float(jump_distance_m)
    model = get_gas_model(gas_model)
    g_gap = float(model.gap_jump_distance(g))  # the thin-gap law of the inner film: g itself
    a = geometry.neck_radius_m
    neck = neck_conductance(ks, a)
    if kg <= 0.0:
        half = neck
        gas = np.zeros_like(neck)
        r_eff = np.where(a > 0, a, geometry.cutoff_radius_m)
    else:
        req = geometry.equivalent_radius_m
        alpha = ks / kg
        length = req / alpha
        c2 = (2.0 * g_gap + geometry.gap_m) * alpha**2 / req
        s_a = a / length
        x = geometry.cutoff_radius_m / length
        eta, mean_log_rel = inner_eta(c2, s_a, x)
        reg = length**2
        gap = geometry.gap_m + reg / req
        film = film_integral(kg, g_gap, gap, req, a, geometry.cutoff_radius_m)
        inner = eta * (neck + film)
        outer = outer_film(kg, g, geometry, model)
        half = inner + outer
        gas = np.maximum(half - eta * neck, 0.0)
        # effective radius of the flux distribution: ln r_e = <ln max> - (ln 4 - 3/2)
        r_eff = geometry.cutoff_radius_m * np.exp(mean_log_rel - DISK_LOG_MEAN)
    body = body_resistance(ks, geometry.radius_i_m, r_eff) + body_resistance(
        ks, geometry.radius_j_m, r_eff
    )
    with np.errstate(divide="ignore"):
        total = np.where(half > 0, 1.0 / (1.0 / np.where(half > 0, half, 1.0) + body), 0.0)
    matrix = np.zeros_like(total)
    if kg > 0.0 and matrix_coefficient > 0.0:
        matrix = matrix_conductance(kg, g, geometry, matrix_coefficient, model)
    return PairConductances(total + matrix, matrix, neck, gas, half, body)
