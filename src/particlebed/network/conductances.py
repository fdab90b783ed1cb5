"""Pair conductances of the thermal network: neck, gas film, spreading and the sphere's body.

One node per sphere (its temperature is that of its centre), one conductance per neighbour
pair (i, j), W/K. Every piece is a closed form or a derived table but the gas matrix's two
constants, fitted to exact solutions of lattices (:func:`matrix_conductance`); nothing is
fitted to the FEM.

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
    r_c (``api.pair_geometry`` from ``solver.face_polygons``: the radius of equal area of the
    part of the pair's radical Voronoi face within the smaller radius). The plain film integral
    overstates the pair by 15-85 % for silica in N2, because near the contact the solid, not
    the gas, limits the flux (the flux must spread from a small spot into the sphere). The
    exact answer of that problem - two half-spaces, the parabolic film h = delta + r^2 / R_eq
    and the neck, solved by collocation in ``network/inner.py`` - is tabulated once as
    eta = F / F_reg and applied here:

        H_inner = eta * [2 k_s a + pi k_g R_eq ln((r_c^2 + R_eq (2 g + delta) + L^2)
                                                  / (a^2 + R_eq (2 g + delta) + L^2))],

    L = R_eq k_g / k_s.

Radial tubes (the gas over the whole face)
    Away from the axis the gas is not a parallel film: each sphere's Voronoi pyramid over the
    face holds the gas it owns, and the tubes along the radii from the two centres to each
    point of the face fill the pores once, whatever the packing (parallel lines of
    neighbouring pairs would cross each other's pores). The tubes over the whole face, minus
    the parabolic film over the disk of r_c already in H_inner, are added as a film integral
    (:func:`outer_film`, :func:`radial_tube`); near the axis the two are the same.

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
    other angles. It is in series: H = 1 / (1 / (H_inner + H_tubes + H_matrix) + S_i + S_j).

Sphere and wall
    An isothermal plane wall (a plate conducting much better than the bed) is a mirror plane:
    a sphere at the gap delta from it, with its image across it, is a pair of equal spheres
    at the gap 2 delta whose radical plane is the wall and stays at the wall's temperature by
    symmetry. The sphere-wall conductance is twice that pair's (:func:`wall_conductances`):
    the neck 4 k_s a (one half-space, Holm), the film to the plane delta + R - sqrt(R^2 - r^2)
    with the spreading of the same inner problem (R_eq = R, its image's film halved), the
    radial tubes from the sphere to its face on the wall, the sphere's body once, the gas
    matrix over that face. The jump distance of the image pair is 2 g, so that the film to
    the wall has a jump at the wall as well as at the sphere, k_g / (h + 2 g) near the axis,
    as between two spheres. The neck is the zero-load JKR
    circle of a sphere on a plane, R* = R (2^(2/3) times a sphere pair's).

Radiation is not a pair conductance here: k_r (``physics/radiation.py``) is added to k_eff.
"""

import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from particlebed.physics.gas_models import GasModel

#: Gauss-Legendre nodes of each of the film's two node sets (:func:`film_nodes`; 12 nodes in
#: float32 match quad to 1e-4 of the whole film, tests/test_network.py).
OUTER_NODES = 12
#: Coefficient C of the gas-matrix conductance C k_g,eff (A_face / d) (A_face / d^2)^q
#: and its exponent q (docs/network.md: fitted together, by least squares, to the exact
#: multipole solutions of the simple-, body- and face-centred cubic arrays without contacts,
#: f = 0.3-0.65, k_s / k_g = 10 and 100: rms 3.2 %; shown on the FEM's SC cells and DEM
#: cubes, which were not fitted).
MATRIX_COEFFICIENT = 0.86
MATRIX_FACE_EXPONENT = 0.5


@dataclass(frozen=True)
class PairGeometry:
    """Condition-independent geometry of the neighbour pairs (SI units).

    ``i``, ``j``: sphere indices (i < j); ``radius_i_m``, ``radius_j_m``; ``gap_m``: surface gap
    (0 for a contact); ``contact``: touching pairs (gap below the contact tolerance);
    ``neck_radius_m``: JKR neck radius (0 without contact); ``cutoff_radius_m``: r_c, where the
    pair's film ends; ``offset_m``: x_j - x_i (N x 3); ``face_area_m2``: area of the pair's
    radical Voronoi face (0: not Voronoi neighbours, no gas); ``porosity``: mean porosity of
    the two spheres' Voronoi cells (clipped to 0.2..0.9 where a cell is open);
    ``sphere_porosity``: each sphere's (None where not known); ``face_outer_radius_m``,
    ``face_cover_inner``, ``face_cover_outer``: the face's farthest vertex from the axis and
    its coverage of the circles of the film's nodes (``solver.FacePolygons``; None for a
    pair made by hand: the disk of r_c)."""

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
    face_outer_radius_m: np.ndarray | None = None
    face_cover_inner: np.ndarray | None = None
    face_cover_outer: np.ndarray | None = None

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
    """Conductances of every pair at one condition, W/K: ``total`` = the network's,
    1 / (1 / (half_space + matrix) + body), and its parts (``neck``: 2 k_s a alone; ``gas``:
    the film part of the inner problem plus the radial tubes; ``half_space``: neck and gas
    with the spreading; ``body_resistance_K_W``: S_i + S_j; ``matrix``: the gas-matrix
    conductance, beside the half-space part; ``tubes``: the radial tubes beyond r_c, the
    part of ``gas`` outside the near-contact problem's disk, :func:`outer_film_parts`; the
    rest of ``gas`` is the gas within r_c)."""

    total_W_K: np.ndarray
    matrix_W_K: np.ndarray
    neck_W_K: np.ndarray
    gas_W_K: np.ndarray
    half_space_W_K: np.ndarray
    body_resistance_K_W: np.ndarray
    tubes_W_K: np.ndarray | None = None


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


def film_nodes() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fractions t and weights (on [0, 1]) of the film's quadrature nodes, :data:`OUTER_NODES`
    each: inner nodes r = a + (r_c - a) t on [a, r_c], gathered towards r_c (t = 1 - (1 -
    u)^2, u Gauss-Legendre; the weights include dt/du), outer nodes r = r_c + (r_out - r_c) t
    on [r_c, r_out] (Gauss-Legendre)."""
    u, w = np.polynomial.legendre.leggauss(OUTER_NODES)
    u = 0.5 * (u + 1.0)
    w = 0.5 * w
    return 1.0 - (1.0 - u) ** 2, w * 2.0 * (1.0 - u), u, w


def radial_tube(r_m: np.ndarray, geometry: PairGeometry) -> tuple[np.ndarray, ...]:
    """The gas between the pair's spheres through the point of their radical plane at distance
    r from the axis, along the two radii that reach it (each sphere's pyramid over its face is
    the gas it owns, so the tubes of all pairs fill the pores once), per area of the face, m:
    the thermal length Lambda_i + Lambda_j of a cone from the sphere's surface to the face
    element, Lambda_i = rho_i^2 (rho_i - R_i) / (s_i R_i) (a spherical shell from R_i to rho_i
    over the solid angle dA s_i / rho_i^3; rho_i = sqrt(r^2 + s_i^2), s_i the plane's
    distance from x_i); the pore size l = rho_i - R_i + rho_j - R_j (``physics/rarefaction.py``:
    d_1 + d_2 at the face point); and the mean ratio J of the face element to the surface
    elements it joins, (rho_i^3 / (s_i R_i^2) + rho_j^3 / (s_j R_j^2)) / 2 (a jump at each
    surface costs g J per face area). Near the axis Lambda is the lens gap, r^2 / R_eq + delta,
    l too, and J = 1. Touching spheres meet at a point (gap 0), so that l = h near the axis (the
    overlap of a neck, a^2 / R, would make l -> 0 at r = a)."""
    ri, rj = geometry.radius_i_m[:, None], geometry.radius_j_m[:, None]
    d = ri + rj + geometry.gap_m[:, None]
    si = (d**2 + ri**2 - rj**2) / (2.0 * d)
    sj = d - si
    r2 = np.asarray(r_m) ** 2
    rho_i, rho_j = np.sqrt(r2 + si**2), np.sqrt(r2 + sj**2)
    length = rho_i**2 * (rho_i - ri) / (si * ri) + rho_j**2 * (rho_j - rj) / (sj * rj)
    pore = (rho_i - ri) + (rho_j - rj)
    jump = 0.5 * (rho_i**3 / (si * ri**2) + rho_j**3 / (sj * rj**2))
    return length, pore, jump


def outer_film(
    gas_conductivity_W_mK: float,
    jump_distance_m: float,
    geometry: PairGeometry,
    gas_model: "str | GasModel" = "knudsen",
) -> np.ndarray:
    """The gas of the pair's radial tubes over its whole face minus the parabolic film of the
    near-contact problem over the disk of radius r_c, W/K: the integral over [a, r_c] of
    r [Theta(r) k_g / L(r) - 2 pi k_g / (delta + r^2 / R_eq + 2 g)] plus that of
    r Theta(r) k_g / L(r) over [r_c, r_out] (Theta(r): the angle of the circle of radius r that
    lies in the face, ``solver.face_polygons``; r_out: the face's farthest vertex), by
    Gauss-Legendre (:func:`film_nodes`). The tube's thermal length L is the gas model's
    film length of :func:`radial_tube`'s Lambda: Lambda (1 + 2 g / l) with the Knudsen model,
    Lambda + 2 g J with the jump model (a jump at each surface); both are k_g / (h + 2 g) near
    the axis, where the two integrands cancel. Where it matters (r ~ R) the gas, not the solid,
    limits the flux, so it is added without the spreading correction. A geometry without face
    coverage (a pair made by hand) takes the whole disk of r_c and nothing beyond."""

    inside, beyond = outer_film_parts(gas_conductivity_W_mK, jump_distance_m, geometry, gas_model)
    return inside + beyond


def outer_film_parts(
    gas_conductivity_W_mK: float,
    jump_distance_m: float,
    geometry: PairGeometry,
    gas_model: "str | GasModel" = "knudsen",
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`outer_film` in its two parts, W/K: within r_c (the tubes minus the parabolic
    film there) and beyond r_c (the tubes alone)."""
    from particlebed.physics.gas_models import get_gas_model

    model = get_gas_model(gas_model)
    g = np.float32(jump_distance_m)
    g_gap = np.float32(model.gap_jump_distance(jump_distance_m))  # the inner film's law
    inside = np.zeros(geometry.n_pairs)
    beyond = np.zeros(geometry.n_pairs)
    for lo, hi, (tube, length, pore, jump, rw, parab) in _outer_nodes(geometry, model):
        # tube = 2 pi r dr Theta / (2 pi): the face's share of each node's ring
        g_tube = g * jump if model.interface_jump else g
        value = tube / model.film_length(length, pore, g_tube)
        if parab is not None:
            value = value - rw / (parab + 2.0 * g_gap)
            inside[lo:hi] += value.sum(axis=1, dtype=np.float64)
        else:
            beyond[lo:hi] += value.sum(axis=1, dtype=np.float64)
    return gas_conductivity_W_mK * inside, gas_conductivity_W_mK * beyond


#: The condition-independent nodes of :func:`outer_film` per live geometry (float32,
#: pairs x OUTER_NODES each: 7-9 arrays, 340-430 bytes per pair), kept while they take at
#: most :data:`NODE_CACHE_BYTES` (a bed of 10^6 spheres makes them anew for each condition,
#: in blocks); an entry goes with its geometry (weak reference), so a bed's sphere pairs and
#: its wall pairs are cached side by side.
_OUTER_CACHE: dict[tuple, tuple] = {}
NODE_CACHE_BYTES = 1 << 30
#: Pairs per block of the nodes' computation (bounds its float64 temporaries).
_NODE_BLOCK = 1 << 18


def _outer_nodes(geometry: PairGeometry, model: "GasModel"):
    """The film's nodes of every pair, in blocks of pairs ``(lo, hi, (tube, Lambda, l, J, rw,
    parab))`` (float32): the inner nodes on [a, r_c] and the outer ones on [r_c, r_out]
    (:func:`film_nodes`): ``tube`` = 2 pi r dr Theta / (2 pi), :func:`radial_tube`'s length,
    pore size and jump factor (None where the model has no interface jump), and for the inner
    nodes the weights 2 pi r dr and the parabola delta + r^2 / R_eq (None for the outer)."""
    jump = bool(model.interface_jump)
    key = (id(geometry), jump)
    hit = _OUTER_CACHE.get(key)
    if hit is not None and hit[0]() is geometry:
        return hit[1]
    arrays = (9 if jump else 7) * OUTER_NODES * 4
    blocks = _node_blocks(geometry, jump)
    if geometry.n_pairs * arrays > NODE_CACHE_BYTES:
        return blocks  # made anew for each condition, block by block
    blocks = list(blocks)
    _OUTER_CACHE[key] = (weakref.ref(geometry), blocks)
    weakref.finalize(geometry, _OUTER_CACHE.pop, key, None)
    return blocks


def _node_blocks(geometry: PairGeometry, jump: bool):
    """The nodes of :func:`_outer_nodes`, block by block (a generator)."""
    t_in, w_in, t_out, w_out = film_nodes()
    f32 = np.float32

    def cast(*arrays):
        return tuple(None if v is None else np.asarray(v, f32) for v in arrays)

    for lo in range(0, geometry.n_pairs, _NODE_BLOCK):
        hi = min(lo + _NODE_BLOCK, geometry.n_pairs)
        part = _slice(geometry, lo, hi)
        a = np.minimum(part.neck_radius_m, part.cutoff_radius_m)[:, None]
        b = part.cutoff_radius_m[:, None]
        r = a + (b - a) * t_in[None, :]
        rw = 2.0 * np.pi * r * w_in[None, :] * (b - a)
        cover = 1.0 if part.face_cover_inner is None else part.face_cover_inner
        length, pore, jf = radial_tube(r, part)
        parab = part.gap_m[:, None] + r**2 / part.equivalent_radius_m[:, None]
        pore = np.maximum(pore, 1e-30)
        yield lo, hi, cast(rw * cover, length, pore, jf if jump else None, rw, parab)
        if part.face_cover_outer is not None:
            c = part.face_outer_radius_m[:, None]
            span = np.maximum(c - b, 0.0)
            r = b + span * t_out[None, :]
            rw = 2.0 * np.pi * r * w_out[None, :] * span
            length, pore, jf = radial_tube(r, part)
            tube = rw * part.face_cover_outer
            pore = np.maximum(pore, 1e-30)
            yield lo, hi, (*cast(tube, length, pore, jf if jump else None), None, None)


def _slice(geometry: PairGeometry, lo: int, hi: int) -> PairGeometry:
    """The pairs lo:hi of ``geometry`` (the per-pair fields; per-sphere ones kept)."""
    from dataclasses import fields, replace

    cut = {}
    for f in fields(geometry):
        v = getattr(geometry, f.name)
        if f.name != "sphere_porosity" and isinstance(v, np.ndarray):
            cut[f.name] = v[lo:hi]
    return replace(geometry, **cut)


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
    """Gas-matrix conductance C k_g / (1 + 2 g / l) (A_face / d) (A_face / d^2)^q, W/K.

    The radial tubes of :func:`outer_film` hold the gas of each pair's two pyramids to lines
    from the centres (adiabatic walls between the pyramids), a constraint that can only lower
    the conductance: the network without this term is 4-38 % below the exact solutions of the
    simple-, body- and face-centred cubic arrays (docs/network.md), the more so the larger the
    faces against the spacing (the simple-cubic array, whose six faces are d^2, most). A
    uniform gas adds exactly k_g A_face / d per pair on the Voronoi (two-point flux)
    discretisation; the lateral gas that the tubes miss is that, weighted by the face's size
    against the spacing, (A_face / d^2)^q, with C and q (:data:`MATRIX_COEFFICIENT`,
    :data:`MATRIX_FACE_EXPONENT`) fitted to the three lattices. It joins the spheres'
    surfaces, so it is in series with their bodies (:func:`pair_conductances`). The Knudsen
    factor l / (l + 2 g) uses the pair's pore size l = 2 V_pore / S = (1/3) (R_i + R_j) eps /
    (1 - eps), eps the porosity of the two spheres' Voronoi cells (``PairGeometry.porosity``):
    the width of the slit of the same volume per surface (a slit of width delta has V / S =
    delta / 2), for which k_g / (1 + 2 g / delta) is exact and which the FEM's local pore
    size l = d_1 + d_2 equals (docs/network.md, "Matrix pore size"). The factor is the gas
    model's ``matrix_factor``, the same for both built-in models (a gas path through the pores
    crosses two interfaces in the jump model too)."""
    from particlebed.physics.gas_models import get_gas_model

    eps = geometry.porosity
    pore = (geometry.radius_i_m + geometry.radius_j_m) * eps / (3.0 * (1.0 - eps))
    d = geometry.distance_m
    area = geometry.face_area_m2
    return (
        coefficient
        * gas_conductivity_W_mK
        * get_gas_model(gas_model).matrix_factor(pore, jump_distance_m)
        * (area / d)
        * (area / d**2) ** MATRIX_FACE_EXPONENT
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
    outer = np.zeros_like(neck)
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
        within, outer = outer_film_parts(kg, g, geometry, model)
        half = inner + within + outer
        gas = np.maximum(half - eta * neck, 0.0)
        # effective radius of the flux distribution: ln r_e = <ln max> - (ln 4 - 3/2)
        r_eff = geometry.cutoff_radius_m * np.exp(mean_log_rel - DISK_LOG_MEAN)
    body = body_resistance(ks, geometry.radius_i_m, r_eff) + body_resistance(
        ks, geometry.radius_j_m, r_eff
    )
    matrix = np.zeros_like(half)
    if kg > 0.0 and matrix_coefficient > 0.0:
        matrix = matrix_conductance(kg, g, geometry, matrix_coefficient, model)
    # the matrix joins the spheres' surfaces: in series with their bodies, like the films
    surface = half + matrix
    with np.errstate(divide="ignore"):
        total = np.where(surface > 0, 1.0 / (1.0 / np.where(surface > 0, surface, 1.0) + body), 0.0)
    return PairConductances(total, matrix, neck, gas, half, body, outer)
