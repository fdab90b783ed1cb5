"""Fixtures that several test files share: the tiny beds and the stubbed study services.

The data behind them (the tiny study's TOML, the jittered grid bed, the fake pour and mesh)
lives in ``study_stubs.py``, which also the subprocess scripts can import; tests take them
as fixtures from here."""

import pytest

import study_stubs


@pytest.fixture
def short_pour():
    """A PackingConfig factory for the short pour that DEM tests continue or compare: 150
    spheres of 330 um poured as a cloud into a 5 x 5 x 12 D box, stopped after ``max_time_s``
    of simulated time (0.03 s: the settling has begun, with contacts and rebuilds)."""
    from particlebed.dem import PackingConfig

    def make(max_time_s: float = 0.03, **changes):
        base = dict(diameter_m=330e-6, n_particles=150, box_D=(5, 5, 12), insertion="cloud")
        return PackingConfig(**{**base, "max_time_s": max_time_s, **changes})

    return make


@pytest.fixture
def grid_bed():
    """The jittered 7 x 7 x 9 grid of touching spheres that stands in for a pour
    (``study_stubs.grid_bed``)."""
    return study_stubs.grid_bed()


@pytest.fixture
def tiny_study_config() -> str:
    """The TOML of the tiny stubbed study: two pressures, DEM and SC, 1.2 D cubes."""
    return study_stubs.TINY_STUDY


@pytest.fixture
def stub_services():
    """The factory of the stubbed study services (``study_stubs.stub_services``): no pour, no
    mesh, the given cube solver and network."""
    return study_stubs.stub_services
