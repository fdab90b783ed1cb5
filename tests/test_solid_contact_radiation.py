"""Solid data, JKR contacts and radiation against outside numbers."""

import pytest

from particlebed.errors import ParameterError
from particlebed.physics.constants import STEFAN_BOLTZMANN_W_m2K4
from particlebed.physics.contact import (
    centre_distance_for_neck,
    effective_modulus,
    jkr_contact_radius,
    jkr_pull_off_force,
)
from particlebed.physics.radiation import radiative_conductivity
from particlebed.physics.solid import load_material, silica


def test_silica_conductivity():
    """physics.md section 4: k_s = 1.37 W/m K at 300 K and 2.00 at 773 K."""
    s = silica()
    assert s.conductivity(300.0) == pytest.approx(1.37, abs=0.01)
    assert s.conductivity(773.0) == pytest.approx(2.00, abs=0.01)
    assert s.density_kg_m3 == 2600 and s.youngs_modulus_Pa == 72e9 and s.poisson_ratio == 0.278


def test_material_outside_table_is_rejected():
    with pytest.raises(ParameterError, match="temperature"):
        silica().conductivity(2000.0)


@pytest.mark.parametrize("name", ["silica", "alumina", "bauxite"])
def test_builtin_materials_load(name):
    m = load_material(name)
    assert m.conductivity(500.0) > 0


def test_material_from_user_file(tmp_path):
    f = tmp_path / "glass.toml"
    f.write_text(
        'name = "glass"\ndensity_kg_m3 = 2500\nyoungs_modulus_Pa = 63e9\npoisson_ratio = 0.22\n'
        "emissivity = 0.9\nmolar_mass_kg_mol = 0.06\n"
        "[conductivity]\ntemperature_K = [250, 900]\nk_W_mK = [1.0, 1.6]\n"
    )
    m = load_material(f)
    assert m.conductivity(575.0) == pytest.approx(1.3)
    f.write_text(f.read_text().replace("0.22", "0.7"))
    with pytest.raises(ParameterError, match="poisson_ratio"):
        load_material(f)


@pytest.mark.parametrize("D, a0", [(23e-6, 84e-9), (67e-6, 172e-9), (330e-6, 498e-9)])
def test_jkr_zero_load_radius(D, a0):
    """physics.md section 4: w = 0.05 J/m^2, E = 72 GPa, nu = 0.278, equal spheres."""
    e_star = effective_modulus(72e9, 0.278)
    assert jkr_contact_radius(D / 4, e_star, 0.05) == pytest.approx(a0, rel=0.01)


def test_jkr_limits():
    """w -> 0 gives Hertz a^3 = 3 F R / (4 E*); at pull-off a = a0 / 4^(1/3) (JKR 1971)."""
    r, e = 50e-6, 40e9
    f = 1e-3
    assert jkr_contact_radius(r, e, 0.0, f) == pytest.approx((3 * f * r / (4 * e)) ** (1 / 3))
    a0 = jkr_contact_radius(r, e, 0.05)
    a_po = jkr_contact_radius(r, e, 0.05, -jkr_pull_off_force(r, 0.05))
    assert a_po == pytest.approx(a0 / 4 ** (1 / 3), rel=1e-9)


def test_centre_distance_for_neck():
    """Equal unit spheres meeting on a circle of radius a: d = 2 sqrt(1 - a^2)."""
    assert centre_distance_for_neck(1.0, 1.0, 0.6) == pytest.approx(1.6)


def test_radiative_conductivity():
    """k_r = 4 sigma T^3 D / (2/eps - 1); physics.md: ~0.03 W/m K for 330 um at 500 C."""
    black = radiative_conductivity(773.15, 330e-6, 1.0)
    assert black == pytest.approx(4 * STEFAN_BOLTZMANN_W_m2K4 * 773.15**3 * 330e-6)
    assert black == pytest.approx(0.0346, rel=0.005)
    assert 0.02 < radiative_conductivity(773.15, 330e-6, 0.85) < 0.035
