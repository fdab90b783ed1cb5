"""Rayleigh multipole reference for cubic arrays of spheres (physics.lattice_multipole)."""

import numpy as np
import pytest

from particlebed.errors import ParameterError
from particlebed.physics import lattice_multipole as lm
from particlebed.physics.bed_models import maxwell_garnett, rayleigh_simple_cubic


def _sph(v):
    r = np.linalg.norm(v)
    return r, np.array([np.arccos(v[2] / r)]), np.array([np.arctan2(v[1], v[0])])


def test_multipole_to_local_matches_direct_evaluation():
    """The translation theorem reproduces the far field of a random multipole near the origin."""
    rng = np.random.default_rng(3)
    source, point = np.array([0.7, -1.1, 1.9]), np.array([0.2, 0.15, -0.25])
    coeffs = {(n, m): rng.normal() + 1j * rng.normal() for n in range(5) for m in range(-n, n + 1)}
    r1, t1, p1 = _sph(point - source)
    direct = sum(
        c * lm.greengard_harmonic(n, m, t1, p1)[0] / r1 ** (n + 1) for (n, m), c in coeffs.items()
    )
    rho, alpha, beta = _sph(source)
    r, t, p = _sph(point)
    local = 0.0
    for j in range(30):
        for k in range(-j, j + 1):
            big_l = sum(
                c
                * lm.multipole_to_local(j, k, n, m)
                * lm.greengard_harmonic(j + n, m - k, alpha, beta)[0]
                / rho ** (j + n + 1)
                for (n, m), c in coeffs.items()
            )
            local += big_l * lm.greengard_harmonic(j, k, t, p)[0] * r**j
    assert abs(local - direct) < 1e-10 * abs(direct)


@pytest.mark.parametrize("order,value", [(4, 3.10822), (6, 0.57333), (8, 3.25929)])
def test_lattice_sums_match_published_values(order, value):
    """S_4, S_6, S_8 of the simple-cubic lattice as tabulated by McPhedran and McKenzie (1978)."""
    assert lm.simple_cubic_lattice_sum(order, 0).real == pytest.approx(value, abs=1e-5)


def test_lattice_sum_does_not_depend_on_the_direct_sum_cube():
    """The continuum tail replaces the far lattice: the direct-sum size must not matter."""
    small, large = (lm.simple_cubic_lattice_sum(4, 4, h).real for h in (8, 16))
    assert small == pytest.approx(large, rel=1e-6)


@pytest.mark.parametrize("f", [0.05, 0.1])
@pytest.mark.parametrize("ratio", [10.0, 1e6])
def test_octupole_truncation_is_rayleighs_formula(f, ratio):
    """Truncated after the octupoles, the system is Rayleigh's 1892 formula (1.305 is rounded)."""
    three = lm._solve(ratio, f, 3)
    assert three == pytest.approx(rayleigh_simple_cubic(f, ratio, 1.0), rel=1e-6)


def test_dilute_limit_and_equal_phases():
    assert lm.simple_cubic_multipole(1e-3, 10.0, 1.0).k_eff_W_mK == pytest.approx(
        maxwell_garnett(1e-3, 10.0, 1.0), rel=1e-9
    )
    assert lm.simple_cubic_multipole(0.4, 2.5, 2.5).k_eff_W_mK == pytest.approx(2.5, rel=1e-12)


def test_converges_in_the_order_and_scales_with_the_matrix():
    r = lm.simple_cubic_multipole(0.4, 100.0, 1.0)
    assert r.change_from_previous_order < 1e-6
    assert lm.simple_cubic_multipole(0.4, 200.0, 2.0).k_eff_W_mK == pytest.approx(
        2.0 * r.k_eff_W_mK, rel=1e-12
    )
    # between Maxwell-Garnett (dipoles only) and the Hashin-Shtrikman upper bound
    assert maxwell_garnett(0.4, 100.0, 1.0) < r.k_eff_W_mK


def test_touching_spheres_are_refused():
    with pytest.raises(ParameterError, match="volume_fraction"):
        lm.simple_cubic_multipole(0.53, 10.0, 1.0)


# ---------------------------------------------------------------- body- and face-centred cubic


@pytest.mark.parametrize("lattice", ["bcc", "fcc"])
def test_bcc_fcc_lattice_sums_do_not_depend_on_the_direct_sum_cube(lattice):
    """The weighted cube of whole cells and the continuum tail replace the far lattice: the
    direct-sum size must not matter (S_4, S_6, S_8 and an M = 4 term)."""
    for order, m in ((4, 0), (6, 0), (8, 0), (4, 4)):
        small, large = (lm.cubic_lattice_sum(order, m, lattice, h).real for h in (6, 10))
        assert small == pytest.approx(large, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("lattice,coefficient", [("sc", 1.305), ("bcc", 0.129), ("fcc", 0.0752)])
def test_rayleigh_coefficient_of_each_lattice(lattice, coefficient):
    """The f^(10/3) coefficient of k = 1 + 3 f / (1/beta - f - c beta_3 f^(10/3)) for perfect
    conductors, the lattice's octupole interaction: 1.305 (SC, Rayleigh 1892), 0.129 (BCC)
    and 0.0752 (FCC) as published by McKenzie, McPhedran and Derrick (1978) and Sangani and
    Acrivos (1983), from the octupole-truncated system at f = 1e-3."""
    s, f = 1e9, 1e-3
    beta, beta3 = (s - 1) / (s + 2), (s - 1) / (s + 4 / 3)
    k = lm._solve(s, f, 3, lattice)
    assert (1 / beta - f - 3 * f / (k - 1)) / (beta3 * f ** (10 / 3)) == pytest.approx(
        coefficient, rel=0.005
    )


@pytest.mark.parametrize("lattice", ["bcc", "fcc"])
def test_bcc_fcc_within_the_hashin_shtrikman_bounds(lattice):
    """Every cubic array is isotropic and obeys the Hashin-Shtrikman bounds (the lower one is
    Maxwell-Garnett); dilute arrays are Maxwell-Garnett; equal phases give the phase."""
    for f in (0.2, 0.5, 0.6):
        for ratio in (10.0, 100.0):
            k = lm.cubic_multipole(lattice, f, ratio, 1.0).k_eff_W_mK
            upper = ratio + (1 - f) / (1 / (1.0 - ratio) + f / (3 * ratio))
            assert maxwell_garnett(f, ratio, 1.0) < k < upper
    assert lm.cubic_multipole(lattice, 1e-3, 10.0, 1.0).k_eff_W_mK == pytest.approx(
        maxwell_garnett(1e-3, 10.0, 1.0), rel=1e-8
    )
    assert lm.cubic_multipole(lattice, 0.5, 2.5, 2.5).k_eff_W_mK == pytest.approx(2.5, rel=1e-12)
    with pytest.raises(ParameterError, match="volume_fraction"):
        lm.cubic_multipole(lattice, lm.CLOSE_PACKED[lattice], 10.0, 1.0)
    with pytest.raises(ParameterError, match="lattice"):
        lm.cubic_multipole("hcp", 0.3, 10.0, 1.0)
