"""The compiled element size (conduction/sizing.py) against its formulas evaluated directly."""

import numpy as np
import pytest

from particlebed.conduction.sizing import SizeField, sizes_at

FAR, MIN = 0.1, 1e-4


def _reference(points, circles, spheres, gas_size):
    """Brute force over every feature: the sizes written out from the module's definitions."""
    centres, radii = spheres
    r2 = np.linalg.norm(points.T[:, None, :] - centres[None], axis=2) ** 2
    gas = np.all(r2 >= radii[None] ** 2 * (1 - 1e-6), axis=1)
    solid = np.any(r2 < radii[None] ** 2 * (1 + 1e-6), axis=1)
    size = np.where(gas, gas_size, FAR)
    for c, n, rho0, kind, s0, dm, g, region, film in circles:
        v = points.T - c
        ax = v @ n
        rho = np.sqrt(np.maximum((v * v).sum(1) - ax**2, 0))
        d = np.hypot(rho - rho0, ax)
        if kind == "threshold":
            s = s0 + g * np.maximum(d - dm, 0)
        else:
            h0, a, b, rstar = film
            s = s0 * (h0 + ((b + d) ** 2 - a * a) / (2 * rstar))
        if region != "all":
            s = np.where(gas if region == "gas" else solid, s, np.inf)
        size = np.minimum(size, s)
    return np.clip(size, MIN, FAR)


def test_sizes_match_the_formulas_everywhere():
    rng = np.random.default_rng(1)
    centres = rng.uniform(0, 2, (6, 3))
    radii = np.full(6, 0.5)
    sf = SizeField(FAR, MIN, (centres, radii), gas_size=0.04)
    circles = []
    for _ in range(40):
        c = rng.uniform(0, 2, 3)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        rho0 = rng.choice([0.0, 0.15])
        region = str(rng.choice(["all", "gas", "solid"]))
        if rng.integers(2):
            s0, dm, g = rng.uniform(0.005, 0.03), rng.uniform(0, 0.2), 0.3
            sf.threshold(c[None], s0, dm, g, n[None], rho0, region)
            circles.append((c, n, rho0, "threshold", s0, dm, g, region, None))
        else:
            film = (rng.uniform(0, 0.01), 0.003, 0.15, 0.25)
            sf.film(c[None], 0.3, film, n[None], rho0, region)
            circles.append((c, n, rho0, "film", 0.3, 0, 0, region, film))
    buf = sf.buffer(-0.5, 2.5)
    pts = rng.uniform(-0.2, 2.2, (3, 20000))
    # points on sphere surfaces count as gas and as solid (gmsh's IncludeBoundary)
    k = rng.integers(6, size=500)
    dirs = rng.normal(size=(500, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    surf = (centres[k] + 0.5 * dirs).T
    pts = np.hstack([pts, surf])
    got = sizes_at(buf, pts)
    want = _reference(pts, circles, (centres, radii), 0.04)
    np.testing.assert_allclose(got, want, rtol=1e-12)
    assert np.ptp(got) > 0.05  # the features act (the test is not of a constant)


def test_circle_distance_and_clamps():
    sf = SizeField(FAR, MIN, (np.zeros((0, 3)), np.zeros(0)))
    sf.threshold(np.zeros((1, 3)), 0.01, 0.0, 0.5, np.array([[0, 0, 1.0]]), 0.3)
    buf = sf.buffer(-1, 1)
    # on the circle, 0.1 above it, at its centre (0.3 from every point of it), far away
    pts = np.array([[0.3, 0, 0], [0, 0.3, 0.1], [0, 0, 0], [0.9, 0.9, 0.9]]).T
    np.testing.assert_allclose(sizes_at(buf, pts), [0.01, 0.06, 0.1, FAR])
    sf2 = SizeField(FAR, MIN, (np.zeros((0, 3)), np.zeros(0)))
    sf2.threshold(np.zeros((1, 3)), 1e-8, 0.0, 0.5)
    assert sizes_at(sf2.buffer(-1, 1), np.zeros((3, 1)))[0] == MIN


@pytest.mark.parametrize(
    "region, inside, surface, outside",
    [("all", 0.01, 0.01, 0.01), ("gas", FAR, 0.01, 0.01), ("solid", 0.01, 0.01, FAR)],
)
def test_regions(region, inside, surface, outside):
    sf = SizeField(FAR, MIN, (np.array([[0.0, 0, 0]]), np.array([0.5])))
    sf.threshold(np.array([[0.5, 0, 0]]), 0.01, 0.5, 0.3, region=region)
    pts = np.array([[0.3, 0, 0], [0.5, 0, 0], [0.7, 0, 0]]).T
    np.testing.assert_allclose(sizes_at(sf.buffer(-1, 1), pts), [inside, surface, outside])


def test_sizes_do_not_depend_on_the_cell_grid(monkeypatch):
    """The grid and the reach test only skip features whose size is above far: any cell size
    gives the same sizes to the last bit, also at points just inside and outside a reach."""
    from particlebed.conduction import sizing

    rng = np.random.default_rng(3)
    centres = rng.uniform(0, 2, (5, 3))
    sf = SizeField(FAR, MIN, (centres, np.full(5, 0.4)), gas_size=0.05)
    c = rng.uniform(0, 2, (30, 3))
    sf.threshold(c[:15], 0.01, 0.05, 0.3, region="gas")
    axes = rng.normal(size=(15, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    sf.film(c[15:], 0.3, (0.002, 0.003, 0.12, 0.25), axes, 0.12)
    # points at 0.999999-1.000001 of each threshold feature's reach (0.05 + 0.09 / 0.3)
    dirs = rng.normal(size=(15, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    edge = [c[:15] + f * 0.35 * dirs for f in (0.999999, 1.0, 1.000001)]
    pts = np.hstack([rng.uniform(-0.3, 2.3, (3, 20000))] + [e.T for e in edge])
    sizes = []
    for cell in (None, 0.05, 0.2, 3.0):
        if cell is not None:
            monkeypatch.setattr(sizing, "_cell_size", lambda reach, width, cell=cell: cell)
        buf = sf.buffer(-0.5, 2.5)
        assert cell is None or buf[4] == cell
        sizes.append(sizes_at(buf, pts))
    # the reference: one cell and no reach test (every feature evaluated at every point)
    rows = buf[int(buf[2]) : int(buf[6])].reshape(-1, sizing._NCOL)
    assert rows.shape[0] == int(buf[1])
    rows[:, sizing._REACH2] = np.inf
    everything = sizes_at(buf, pts)
    for s in sizes:
        np.testing.assert_array_equal(s, everything)
    assert np.ptp(everything) > 0.05


def test_cell_lists_hold_every_ball_that_touches_the_cell():
    from particlebed.conduction.sizing import _bin

    rng = np.random.default_rng(4)
    centres, reach = rng.uniform(-0.2, 1.2, (40, 3)), rng.uniform(0.0, 0.4, 40)
    lo, cell, nx = 0.0, 0.25, 4
    start, items = _bin(centres, reach, lo, cell, nx)
    for i in range(nx):
        for j in range(nx):
            for m in range(nx):
                c = (i * nx + j) * nx + m
                box_lo = lo + cell * np.array([i, j, m])
                box_lo[np.array([i, j, m]) == 0] = -np.inf  # the edge cells hold what is beyond
                box_hi = lo + cell * (np.array([i, j, m]) + 1)
                box_hi[np.array([i, j, m]) == nx - 1] = np.inf
                # the objects whose bounding box of the ball overlaps the cell, in order
                want = np.nonzero(
                    np.all(
                        (centres + reach[:, None] >= box_lo) & (centres - reach[:, None] < box_hi),
                        axis=1,
                    )
                )[0]
                got = items[int(start[c]) : int(start[c + 1])].astype(int)
                np.testing.assert_array_equal(got, want)
