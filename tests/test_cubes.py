"""`--cubes N`: N non-overlapping cubes of one bed, each meshed and solved, averaged with their
sample standard deviation (conduction.geometry.cube_centres, conduction.conductivity(cubes=),
`particlebed conductivity/run/reproduce --cubes`)."""

import json
import types
from dataclasses import replace

import numpy as np
import pytest

from particlebed.cli.main import main
from particlebed.conduction import ConductivityResult, CubesResult, LatticeSpec, conductivity
from particlebed.conduction.geometry import CUBE_GAP_D, cube_centres, cube_from_packing
from particlebed.errors import ParameterError
from particlebed.physics.solid import silica
from particlebed.structure import Packing
from particlebed.structure.analysis import free_surface_height
from study_stubs import TINY_STUDY, D, grid_bed, stub_services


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


def _no_meshing(*args, **kwargs):
    raise AssertionError("meshed before the cubes were checked")


def test_too_many_cubes_and_lattices_are_refused_before_meshing(recwarn):
    """(In the keyword form of the previous release: it still works, with a warning.)"""
    from particlebed.conduction import CubePipeline

    fake = {"pipeline": CubePipeline(mesher=_no_meshing)}
    bed = _bed()  # 1 x 1 x 3 cubes of 1.2 D
    with pytest.raises(
        ParameterError, match=r"cubes: invalid value 4; allowed: an integer from 1 to 3 "
    ):
        conductivity(bed, edge_D=1.2, cubes=4, resolution="quick", **fake)
    with pytest.raises(ParameterError, match="cubes.*lattice"):
        conductivity(LatticeSpec("sc", D), cubes=2, **fake)
    with pytest.raises(ParameterError, match="cubes"):
        conductivity(bed, edge_D=1.2, cubes=0, **fake)
    with pytest.raises(ParameterError, match="centre"):
        conductivity(bed, edge_D=1.2, cubes=2, centre_m=(1e-3, 1e-3, 1e-3), **fake)
    with pytest.raises(ParameterError, match="cube"):
        cube_centres(bed, 3.0, 1)  # not even one fits


def _fake_solve(geom, material, conditions, options, **kw):
    """A stand-in for cube_conductivity: k from the cube's place and necks, no mesh."""
    from particlebed.conduction import ConductivityCase

    x, y, z = np.array(geom.cube_origin_m) / geom.diameter_m
    k_s = 0.001 * len(geom.contacts) + 1e-3 * (x + 2 * y + 4 * z)
    cases = [
        ConductivityCase(T, P, k_s + 1e-6 * P, k_s, 1e-6 * P, 1.0, 0.02, None, 0.0, 1, 0.0)
        for T, P in conditions.conditions
    ]
    n = len(geom.radii_D)
    args = ("packing", geom.diameter_m, geom.edge_m, 0.5, n, len(geom.contacts), 0.0, 0.0)
    return ConductivityResult(*args, n_elements=100 * n, n_nodes=n, cases=cases), None


def test_several_cubes_are_their_mean_and_spread():
    """conductivity(cubes=N) solves each cube on its own: the statistics are the mean and the
    sample standard deviation of the cubes' own values; cubes=1 is the plain result."""
    import particlebed.conduction.api as api
    from particlebed.conduction import ConditionGrid, CubeOptions, CubePipeline

    fake = CubePipeline(mesher=lambda geom, res, **_: types.SimpleNamespace(n_elements=1))
    fake = replace(fake, solver=_fake_solve)
    bed = _bed(jitter=0.02)
    grid = ConditionGrid(pressures_Pa=(2666.4, 101325.0))
    one = conductivity(bed, grid, CubeOptions(edge_D=1.2), pipeline=fake)
    assert isinstance(one, ConductivityResult)
    res = conductivity(bed, grid, CubeOptions(edge_D=1.2, cubes=3), pipeline=fake)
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


# ---------------------------------------------------------------- run / reproduce --cubes
@pytest.fixture
def stubbed():
    """run_study without a pour or a mesh: the bed is :func:`study_stubs.grid_bed` (room for
    2 x 2 x 3 cubes of 1.2 D: the middle lies between cubes), every 'mesh' a marker file and
    every solve :func:`_fake_solve`. Returns the list of solved cubes' origins (D), one entry
    per solve."""
    import types

    from particlebed.study import use_services

    solved = []

    def solve(geom, material, conditions, options, mesh=None, on_case=None, **kwargs):
        solved.append(tuple(np.round(np.array(geom.cube_origin_m) / geom.diameter_m, 6)))
        result, _ = _fake_solve(geom, material, conditions, options)
        for c in result.cases:
            on_case(c)
        return types.SimpleNamespace(timings_s={"solves": 0.0}, to_dict=result.to_dict), None

    with use_services(stub_services(0.55, solve)):
        yield solved


def _case(out, cube: int) -> dict:
    """The stored 27 C, 760 Torr case of DEM cube ``cube`` (0: no index in the name)."""
    import re

    name = re.compile(rf"dem_330um_s\d+{f'_c{cube}' if cube else ''}_300.15K_101325.0Pa.json")
    (path,) = [p for p in out.glob("cases/dem_*.json") if name.fullmatch(p.name)]
    return json.loads(path.read_text())


def _results(out):
    import csv

    rows = list(csv.DictReader((out / "results.csv").open()))
    return {(r["structure"], round(float(r["pressure_Pa"]), 2)): r for r in rows}


def test_run_cubes_rows_are_the_mean_and_spread_of_their_cases(stubbed, tmp_path, capsys):
    """`run --cubes 3`: one row per (structure, T, P), the DEM rows the mean of the three
    cubes' case files with their sample standard deviations and n_cubes; the SC rows one cell
    (NaN std, null in results.json); cubes stored under their own names."""
    cfg = tmp_path / "bed.toml"
    cfg.write_text(TINY_STUDY)
    out = tmp_path / "out"
    assert main(["run", str(cfg), "--out", str(out), "--cubes", "3"]) == 0
    assert len(stubbed) == 4  # three DEM cubes and the SC cell
    rows = _results(out)
    assert len(rows) == 6  # (dem, sc) x (20, 760 Torr, vacuum)
    cases = [_case(out, k) for k in range(3)]
    k = np.array([c["k_sg_W_mK"] for c in cases])
    gas = rows[("dem", 101325.0)]
    assert int(gas["n_cubes"]) == 3 and len(set(k)) == 3
    assert float(gas["k_sg_W_mK"]) == pytest.approx(k.mean(), rel=1e-9)
    assert float(gas["k_sg_std_W_mK"]) == pytest.approx(k.std(ddof=1), rel=1e-6)
    assert float(gas["k_eff_std_W_mK"]) == pytest.approx(k.std(ddof=1), rel=1e-6)
    assert float(gas["k_s_std_W_mK"]) > 0 and float(gas["k_g_std_W_mK"]) >= 0
    assert int(gas["n_elements"]) == 21  # the cubes' total
    vacuum = [r for (s, p), r in rows.items() if s == "dem" and p < 2]
    assert int(vacuum[0]["n_cubes"]) == 3 and float(vacuum[0]["k_sg_std_W_mK"]) > 0
    sc = rows[("sc", 101325.0)]
    assert int(sc["n_cubes"]) == 1 and sc["k_eff_std_W_mK"] == "nan"
    (sc_json,) = [
        r
        for r in json.loads((out / "results.json").read_text())
        if r["structure"] == "sc"
        if r["pressure_Pa"] > 1e5
    ]
    assert sc_json["k_eff_std_W_mK"] is None and sc_json["n_cubes"] == 1
    assert "cubes" not in cases[0]["inputs"]["study"]  # one-cube keys as before --cubes
    assert "mean of 3 non-overlapping cubes" in (out / "report.md").read_text()
    assert (out / "fig6_contributions.png").is_file()


def test_a_rerun_with_another_number_of_cubes_uses_exactly_its_cubes(stubbed, tmp_path, capsys):
    """3 cubes, then 2 (both reused, the third's files not read), then 1: the central cube,
    which is not the grid's first here, is solved again and the row is its own value."""
    cfg = tmp_path / "bed.toml"
    cfg.write_text(TINY_STUDY.replace('["dem", "sc"]', '["dem"]'))
    out = tmp_path / "out"
    assert main(["run", str(cfg), "--out", str(out), "--cubes", "3"]) == 0
    three = list(stubbed)
    k = [_case(out, i)["k_sg_W_mK"] for i in range(3)]
    capsys.readouterr()
    assert main(["run", str(cfg), "--out", str(out), "--cubes", "2"]) == 0
    err = capsys.readouterr().err
    assert stubbed == three  # nothing solved again
    assert "dem cube 2/2: reused 2 of 2 conditions" in err
    gas = _results(out)[("dem", 101325.0)]
    assert int(gas["n_cubes"]) == 2
    assert float(gas["k_sg_W_mK"]) == pytest.approx((k[0] + k[1]) / 2, rel=1e-9)

    assert main(["run", str(cfg), "--out", str(out)]) == 0  # --cubes 1: the central cube
    err = capsys.readouterr().err
    assert len(stubbed) == 4 and stubbed[-1] not in three  # a cube of its own, solved now
    assert "dem: 2 stored conditions had other inputs, solved again" in err
    gas = _results(out)[("dem", 101325.0)]
    assert int(gas["n_cubes"]) == 1 and gas["k_sg_std_W_mK"] == "nan"
    central = cube_from_packing(grid_bed(), silica(), 1.2)
    (origin,) = {tuple(np.round(np.array(central.cube_origin_m) / D, 6))}
    assert stubbed[-1] == origin
    (row,) = [r for r in json.loads((out / "results.json").read_text()) if r["pressure_Pa"] > 1e5]
    assert row["k_sg_W_mK"] == _case(out, 0)["k_sg_W_mK"] != k[0]  # that cube's, exactly


def test_reproduce_cubes_are_checked_before_any_pour_and_reach_the_dem_cube(tmp_path):
    from particlebed import reproduce as rp

    def stop(*args, **kwargs):
        raise AssertionError("poured before the cubes were checked")

    with rp.use_stages(rp.ReproduceStages(pour=stop, run=stop)):
        with pytest.raises(ParameterError, match=r"cubes: invalid value 7; allowed: <= 6"):
            rp_reproduce(tmp_path, quick=True, cubes=7)  # 1 x 1 x 6 cubes of 3 D at most
        with pytest.raises(ParameterError, match="cubes"):
            rp_reproduce(tmp_path, quick=True, cubes=1.5)

    study, _ = rp.task_configs(rp.ReproduceTask(23e-6, False, True, "x", cubes=2))
    assert study.cubes == 2 and study.structures == ("dem", "sc")  # the SC cell stays one

    order = []

    def task(t):
        order.append(("run", t.label))
        row = {"structure": t.structure, "diameter_m": t.diameter_m, "temperature_K": 300.0}
        return [{**row, "pressure_Pa": 1e5}], {}, {}

    def pour(t):
        order.append(("pour", t.label))
        return 0.0

    with rp.use_stages(rp.ReproduceStages(pour=pour, run=task)):
        res = rp.reproduce(tmp_path, quick=True, workers=1, progress=False, cubes=2)
    assert [o for o, _ in order[:3]] == ["pour"] * 3 and len(order) == 9  # every bed first
    assert any("mean of 2 non-overlapping cubes" in n for n in res.notes)


def rp_reproduce(*args, **kwargs):
    from particlebed.reproduce import reproduce

    return reproduce(*args, progress=False, workers=1, **kwargs)


def test_figures_draw_the_spread_of_the_cubes():
    """Fig. 4: error bars from k_eff_std_W_mK where a row has one (none for the SC cell's NaN
    or null); Fig. 6: the spread of k_s and k_g at the top of their segments."""
    import math

    from matplotlib.container import ErrorbarContainer

    import particlebed.visuals.study as fig

    kept = []
    rows = []
    for s, std in (("dem", 0.01), ("sc", math.nan)):
        for tc in (27, 700):
            rows.append(
                {
                    "structure": s,
                    "diameter_m": D,
                    "temperature_K": tc + 273.15,
                    "pressure_Pa": 101325.0,
                    "k_eff_W_mK": 0.2,
                    "k_s_W_mK": 0.01,
                    "k_g_W_mK": 0.18,
                    "k_r_W_mK": 0.01,
                    "k_zbs_W_mK": math.nan,
                    "k_eff_std_W_mK": std,
                    "k_s_std_W_mK": std / 2,
                    "k_g_std_W_mK": None if s == "sc" else std,
                }
            )
    kept.append(fig.plot_k_vs_temperature(rows, None))  # the returned Figure
    bars = [c for c in kept[-1].axes[0].containers if isinstance(c, ErrorbarContainer)]
    assert [c.has_yerr for c in bars] == [True, False]  # dem, then sc
    kept.append(fig.plot_contributions(rows, None))  # the returned Figure
    ax = kept[-1].axes[0]
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    assert len(bars) == 2  # k_s and k_g
    assert "\u00b11 std (k_s, k_g)" in [t.get_text() for t in ax.get_legend().get_texts()]
