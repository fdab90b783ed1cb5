"""Closed-form bed models: limits and bounds from the literature."""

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
