"""`--cubes N`: N non-overlapping cubes of one bed, each meshed and solved, averaged with their
sample standard deviation (conduction.geometry.cube_centres, conduction.conductivity(cubes=),
`particlebed conductivity/run/reproduce --cubes`)."""

import json

import numpy as np
import pytest

from particlebed.cli.main import main
from particlebed.conduction import ConductivityResult, CubesResult, LatticeSpec, conductivity
from particlebed.conduction.geometry import CUBE_GAP_D, cube_centres, cube_from_packing
from particlebed.errors import ParameterError
from particlebed.physics.solid import silica
from particlebed.structure import Packing
from particlebed.structure.analysis import free_surface_height

D = 330e-6


def _bed(nx=6, ny=6, nz=9, spacing=1.0, box_z=12.0, jitter=0.0) -> Packing:
    """Spheres of D on a cubic grid (touching at spacing 1), 0.5 D from the walls, optionally
    jittered: a bed whose free surface is at about nz D."""
    g = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1)
    x = (g.reshape(-1, 3) * spacing + 0.5) * D
    if jitter:
        x = x + np.random.default_rng(3).uniform(-jitter, jitter, x.shape) * D
    box = ((nx - 1) * spacing + 1) * D, ((ny - 1) * spacing + 1) * D, box_z * D
    return Packing(x, np.full(len(x), D / 2), box)


@pytest.fixture
def coarse(monkeypatch):
    """A coarse mesh resolution (about a second a small cube) beside the named ones."""
    from particlebed.conduction import mesh

    monkeypatch.setitem(mesh.RESOLUTIONS, "coarse", mesh.RESOLUTIONS["quick"].scaled(4.0))


@pytest.mark.parametrize(
    ("bed", "edge"),
    [
        (_bed(), 1.2),
        (_bed(12, 10, 14, spacing=1.05, box_z=20.0, jitter=0.02), 2.0),
        (_bed(15, 15, 18, box_z=20.0), 4.0),
        (_bed(9, 8, 10, box_z=14.0), 1.0),
    ],
)
def test_cube_centres_do_not_overlap_and_stay_in_the_allowed_region(bed, edge):
    d = bed.mean_diameter_m
    box = np.array(bed.box_m) / d
    top = free_surface_height(bed) / d
    with pytest.raises(ParameterError, match="cubes") as exc:
        cube_centres(bed, edge, 10_000)
    most = int(str(exc.value).split("from 1 to ")[1].split()[0])
    assert most >= 2
    centres = cube_centres(bed, edge, most) / d
    lo, hi = centres - edge / 2, centres + edge / 2
    assert np.all(lo[:, :2] >= 2.0 - 1e-9) and np.all(hi[:, :2] <= box[:2] - 2.0 + 1e-9)
    assert np.all(lo[:, 2] >= 2.0 - 1e-9) and np.all(hi[:, 2] <= top - 2.0 + 1e-9)
    for i in range(most):
        for j in range(i):  # apart by the gap along some axis: no overlap even after shifts
            assert np.abs(centres[i] - centres[j]).max() >= edge + CUBE_GAP_D - 1e-9
    # a larger N adds cubes and keeps the first ones; every cube can be cut
    for n in range(2, most):
        np.testing.assert_array_equal(cube_centres(bed, edge, n), cube_centres(bed, edge, most)[:n])
    middle = np.array([box[0] / 2, box[1] / 2, top / 2])
    from_middle = np.linalg.norm(centres - middle, axis=1)
    assert from_middle[0] == pytest.approx(from_middle.min())  # the middle-most first
    from_first = np.linalg.norm(centres - centres[0], axis=1)
    assert from_first[1] == pytest.approx(from_first.max())  # then the farthest from it


def test_one_cube_is_the_central_cube_to_the_last_bit():
    bed = _bed(9, 8, 10, spacing=1.02, box_z=14.0, jitter=0.01)
    default = cube_from_packing(bed, silica(), 2.0)
    (c,) = cube_centres(bed, 2.0, 1)
    placed = cube_from_packing(bed, silica(), 2.0, centre_m=tuple(c))
    assert placed.cube_origin_m == default.cube_origin_m
    for name in ("centres_D", "radii_D", "contacts", "neck_radii_D", "neck_points_D"):
        np.testing.assert_array_equal(getattr(placed, name), getattr(default, name))


def test_too_many_cubes_and_lattices_are_refused_before_meshing(monkeypatch):
    import particlebed.conduction.study as study

    def no_meshing(*args, **kwargs):
        raise AssertionError("meshed before the cubes were checked")

    monkeypatch.setattr(study, "build_mesh", no_meshing)
    bed = _bed()  # 1 x 1 x 3 cubes of 1.2 D
    with pytest.raises(
        ParameterError, match=r"cubes: invalid value 4; allowed: an integer from 1 to 3 "
    ):
        conductivity(bed, edge_D=1.2, cubes=4, resolution="quick")
    with pytest.raises(ParameterError, match="cubes.*lattice"):
        conductivity(LatticeSpec("sc", D), cubes=2)
    with pytest.raises(ParameterError, match="cubes"):
        conductivity(bed, edge_D=1.2, cubes=0)
    with pytest.raises(ParameterError, match="centre"):
        conductivity(bed, edge_D=1.2, cubes=2, centre_m=(1e-3, 1e-3, 1e-3))
    with pytest.raises(ParameterError, match="cube"):
        cube_centres(bed, 3.0, 1)  # not even one fits


def _fake_solve(geom, material, gas, temps, press, resolution=None, **kwargs):
    """A stand-in for cube_conductivity: k from the cube's place and necks, no mesh."""
    from particlebed.conduction import ConductivityCase

    k_s = 0.001 * len(geom.contacts) + 1e-3 * geom.cube_origin_m[2] / geom.diameter_m
    cases = [
        ConductivityCase(T, P, k_s + 1e-6 * P, k_s, 1e-6 * P, 1.0, 0.02, None, 0.0, 1, 0.0)
        for T in temps
        for P in press
    ]
    n = len(geom.radii_D)
    args = ("packing", geom.diameter_m, geom.edge_m, 0.5, n, len(geom.contacts), 0.0, 0.0)
    return ConductivityResult(*args, n_elements=100 * n, n_nodes=n, cases=cases), None


def test_several_cubes_are_their_mean_and_spread(monkeypatch):
    """conductivity(cubes=N) solves each cube on its own: the statistics are the mean and the
    sample standard deviation of the cubes' own values; cubes=1 is the plain result."""
    import particlebed.conduction.api as api

    monkeypatch.setattr(api, "cube_conductivity", _fake_solve)
    bed = _bed(jitter=0.02)
    one = conductivity(bed, edge_D=1.2, cubes=1, pressures_Pa=(2666.4, 101325.0))
    assert isinstance(one, ConductivityResult)
    res = conductivity(bed, edge_D=1.2, cubes=3, pressures_Pa=(2666.4, 101325.0))
    assert isinstance(res, CubesResult) and res.n_cubes == 3 and len(res.statistics) == 2
    assert res.cubes[0].cases == one.cases  # an odd grid: its first cube is the central one
    for i, st in enumerate(res.statistics):
        k = np.array([r.cases[i].k_sg_W_mK for r in res.cubes])
        assert len(set(k)) == 3 and st.n_cubes == 3
        assert st.k_sg_W_mK == pytest.approx(k.mean(), rel=1e-12)
        assert st.k_sg_std_W_mK == pytest.approx(k.std(ddof=1), rel=1e-12)
    d = res.to_dict()
    assert len(d["cubes"]) == 3 and "k_sg_W_mK" not in d  # flat keys for one condition only
    single = api.cube_statistics([one])[0]
    assert single.n_cubes == 1 and np.isnan(single.k_sg_std_W_mK)


def test_conductivity_cli_prints_each_cube_and_the_mean(coarse, tmp_path, capsys):
    """`particlebed conductivity --cubes 2` (real meshes): a line per cube and condition, the
    mean +- standard deviation; result.json (what --json prints) holds both."""
    from particlebed.io.packing import write_csv

    path = write_csv(_bed(jitter=0.02), tmp_path / "bed.csv")
    argv = ["conductivity", str(path), "--cube", "1.2", "--resolution", "coarse", "--cubes", "2"]
    capsys.readouterr()
    assert main([*argv, "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    d = json.loads((tmp_path / "out" / "result.json").read_text())
    assert d["n_cubes"] == 2 and len(d["cubes"]) == 2 and len(d["centres_m"]) == 2
    k = np.array([c["k_sg_W_mK"] for c in d["cubes"]])
    assert k[0] != k[1] and d["k_sg_W_mK"] == pytest.approx(k.mean(), rel=1e-12)
    assert d["statistics"][0]["k_sg_std_W_mK"] == pytest.approx(k.std(ddof=1), rel=1e-12)
    assert d["k_s_std_W_mK"] > 0 and "provenance" in d
    assert (tmp_path / "out" / "cube_1" / "temperature.vtu").is_file()
    assert "cube 1 of 2" in out and "cube 2 of 2" in out and "mean of 2 cubes" in out
    assert f"k_sg = {d['k_sg_W_mK']:.5g} +- {d['k_sg_std_W_mK']:.2g}" in out
