"""Closed-form bed models: limits and bounds from the literature."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from particlebed.physics import bed_models as bm


def test_zbs_tends_to_gas_as_porosity_to_one():
    """Without rarefaction and radiation, psi -> 1 leaves only the gas."""
    r = bm.zehner_bauer_schlunder(1 - 1e-9, 1.4, 0.026, 1e-6, 300.0, 1e-9)
    assert r.k_eff_W_mK == pytest.approx(0.026, rel=1e-4)


def test_zbs_knudsen_factor():
    """k_G = 1/(1 + l/D); psi -> 1 gives k_G k_g (VDI Heat Atlas D6.3)."""
    r = bm.zehner_bauer_schlunder(1 - 1e-9, 1.4, 0.026, 1e-5, 300.0, 1e-9, 1e-5)
    assert r.parts["knudsen_factor_kG"] == pytest.approx(0.5)
    assert r.k_eff_W_mK == pytest.approx(0.013, rel=1e-4)


def test_zbs_typical_bed():
    """Glass-like spheres in air at psi = 0.4, k_s/k_g = 50: VDI Heat Atlas Fig. (D6.3) gives
    k/k_g of about 7-9 without flattening, radiation or rarefaction."""
    r = bm.zehner_bauer_schlunder(0.4, 50.0, 1.0, 1e-3, 300.0, 1e-12, flattening=0.0)
    assert 6.0 < r.k_eff_W_mK < 10.0


def test_maxwell_garnett_dilute_limit():
    """k/k_m = 1 + 3 f beta + O(f^2) (Maxwell 1873)."""
    f, a = 1e-4, 10.0
    beta = (a - 1) / (a + 2)
    k = bm.maxwell_garnett(f, a, 1.0)
    assert (k - 1.0) / f == pytest.approx(3 * beta, rel=1e-3)


def test_rayleigh_dilute_equals_maxwell():
    f = 1e-3
    assert bm.rayleigh_simple_cubic(f, 10.0, 1.0) == pytest.approx(
        bm.maxwell_garnett(f, 10.0, 1.0), rel=1e-6
    )


def test_hashin_shtrikman_equal_phases():
    lo, hi = bm.hashin_shtrikman_bounds(0.3, 2.0, 2.0)
    assert lo == hi == pytest.approx(2.0)


@settings(max_examples=60, deadline=None)
@given(psi=st.floats(0.26, 0.6), ratio=st.floats(2.0, 1000.0))
def test_bounds_are_ordered(psi, ratio):
    """series <= HS lower = Maxwell-Garnett <= HS upper <= parallel, and the bed models lie
    between the Wiener bounds."""
    ks, kg = ratio, 1.0
    s, p = bm.series(psi, ks, kg), bm.parallel(psi, ks, kg)
    lo, hi = bm.hashin_shtrikman_bounds(1 - psi, ks, kg)
    assert s <= lo * (1 + 1e-12)
    assert lo == pytest.approx(bm.maxwell_garnett(1 - psi, ks, kg))
    assert lo <= hi <= p * (1 + 1e-12)
    for k in (
        bm.kunii_smith(psi, ks, kg).k_eff_W_mK,
        bm.zehner_bauer_schlunder(psi, ks, kg, 1e-3, 300.0, 1e-12).k_eff_W_mK,
    ):
        assert s <= k <= p


def test_zbs_core_is_continuous_where_n_vanishes():
    """N = 0 is a removable singularity of the ZBS core term, with and without radiation: k_c is
    smooth in the Knudsen factor k_G across it (a pole there made k_eff negative at 20 Torr and
    700 C). Checked against the closed form itself a little away from N = 0."""
    kp, B = 35.4, 1.873
    for krad in (0.0, 0.16, 0.8):
        a = (1 - B) * (1 + krad / kp)
        c = B * (1 + krad / kp) - B / kp
        k0 = -a / c  # N(k0) = 0
        ks = [
            bm._zbs_core(kp, krad, k0 * (1 + e), B)
            for e in (-0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2)
        ]
        assert all(k > 0 for k in ks)
        assert np.all(np.diff(ks) > 0)  # more gas conduction (larger k_G), more core conduction
        mid = np.interp(0.0, [-0.05, 0.05], [ks[2], ks[4]])
        assert ks[3] == pytest.approx(mid, rel=0.02)


def test_zbs_core_rarefied_limit_is_radiation_through_the_core():
    """k_G -> 0 (no gas conduction): without radiation k_c -> k_G -> 0; with radiation the core
    still carries (B + 1)/B k_rad / (1 + k_rad/k_p) (leading order of the closed form), > 0."""
    kp, B, krad = 35.4, 1.873, 0.16
    assert bm._zbs_core(kp, 0.0, 1e-6, B) == pytest.approx(1e-6, rel=1e-2)
    assert bm._zbs_core(kp, krad, 1e-7, B) == pytest.approx(
        (B + 1) / B * krad / (1 + krad / kp), rel=1e-3
    )


@pytest.mark.parametrize("d", [23e-6, 67e-6, 330e-6])
def test_zbs_is_positive_over_the_paper_grid(d):
    """Silica in N2, 0.01-760 Torr, 27-700 C: k_eff > 0 and it does not fall with pressure."""
    from particlebed.physics.gas import gas_interface, gas_species
    from particlebed.physics.solid import silica

    mat = silica()
    for T in (300.15, 693.15, 973.15):
        ks = []
        for P_torr in (0.01, 1.0, 20.0, 100.0, 760.0):
            P = P_torr * 101325.0 / 760.0
            gi = gas_interface("N2", T, P, mat.molar_mass_kg_mol)
            lmod = bm.zbs_modified_mean_free_path(
                T,
                P,
                gi.state.conductivity_W_mK,
                gi.state.cp_J_kgK,
                gas_species("N2").molar_mass_kg_mol,
                gi.accommodation_coefficient,
            )
            k_g = gi.state.conductivity_W_mK
            ks.append(
                bm.zehner_bauer_schlunder(
                    0.41, mat.conductivity(T), k_g, d, T, 0.85, lmod
                ).k_eff_W_mK
            )
        assert min(ks) > 0
        assert np.all(np.diff(ks) > 0)
