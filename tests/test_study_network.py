"""`run` / `reproduce --model fem|network|both`: the DEM bed's thermal network as rows of the
study (a ``model`` column on every row), stored and reused like the FEM cases; the default
(fem) keeps its rows and keys. The pour and the FEM solves are stubbed (plumbing only); the
network is the real one on a small bed (a second)."""

import csv
import json
import types

import pytest

from particlebed.cli.main import main
from particlebed.errors import ParameterError
from study_stubs import TINY_STUDY, D, stub_services


@pytest.fixture
def stubbed():
    """run_study without a pour or a mesh (the bed is :func:`study_stubs.grid_bed`, every
    solve a stand-in); the network is real but counted. Returns the log: ("fem", structure)
    per FEM cube solved, ("network", n conditions) per network call."""
    import particlebed.network
    from particlebed.conduction import ConductivityCase, ConductivityResult
    from particlebed.study import use_services

    log = []

    def solve(geom, material, conditions, options, mesh=None, on_case=None, **kwargs):
        log.append(("fem", "dem" if geom.structure == "packing" else geom.structure))
        cases = [
            ConductivityCase(T, P, 0.01 + 1e-6 * P, 0.01, 1e-6 * P, 1.0, 0.02, None, 0.0, 1, 0.0)
            for T, P in conditions.conditions
        ]
        for c in cases:
            on_case(c)
        n = len(geom.radii_D)
        args = ("packing", geom.diameter_m, geom.edge_m, 0.5, n, 0, 0.0, 0.0)
        res = ConductivityResult(*args, n_elements=7, n_nodes=n, cases=cases)
        return types.SimpleNamespace(timings_s={"solves": 0.0}, to_dict=res.to_dict), None

    network = particlebed.network.network_conductivity

    def counted(packing, conditions, *args, **kwargs):
        log.append(("network", len(conditions.conditions)))
        return network(packing, conditions, *args, **kwargs)

    with use_services(stub_services(0.52, solve, network=counted)):
        yield log


def _run(tmp_path, capsys, *options, config=TINY_STUDY) -> tuple[dict, str]:
    """``particlebed run`` into tmp_path/out; the results.csv rows by (structure, model, P)
    and stderr."""
    cfg = tmp_path / "bed.toml"
    cfg.write_text(config)
    out = tmp_path / "out"
    capsys.readouterr()
    assert main(["run", str(cfg), "--out", str(out), *options]) == 0
    rows = list(csv.DictReader((out / "results.csv").open()))
    by = {(r["structure"], r["model"], round(float(r["pressure_Pa"]), 2)): r for r in rows}
    assert len(by) == len(rows)
    return by, capsys.readouterr().err


def test_default_run_has_fem_rows_only_and_the_keys_it_had(stubbed, tmp_path, capsys):
    """No --model: every row says fem, no network is solved or stored, and the model is in no
    FEM case or mesh key (a default run reuses the cases stored before the option)."""
    from particlebed.conduction.geometry import lattice_cube
    from particlebed.conduction.mesh import RESOLUTIONS
    from particlebed.physics.solid import silica
    from particlebed.study import StudyConfig, case_key, mesh_key

    rows, _ = _run(tmp_path, capsys)
    assert {m for _, m, _ in rows} == {"fem"} and len(rows) == 6
    assert all(kind == "fem" for kind, _ in stubbed)
    out = tmp_path / "out"
    assert not list(out.glob("cases/network_*"))
    (case,) = out.glob("cases/dem_*_101325.0Pa.json")
    assert "model" not in json.loads(case.read_text())["inputs"]["study"]
    geom = lattice_cube("sc", D, silica(), 1)
    keys = []
    for model in ("fem", "network", "both"):
        study = StudyConfig(model=model)
        m = mesh_key(geom, RESOLUTIONS["default"], study)
        keys.append((m, case_key(study, silica(), "sc", m, {"cells": 1}, 300.15, 101325.0)[0]))
    assert keys[0] == keys[1] == keys[2]
    assert "| structure | model |" in (out / "report.md").read_text()


def test_network_rows_are_stored_reused_and_recomputed_for_a_changed_gas(stubbed, tmp_path, capsys):
    """--model both: network rows beside the FEM's (the bed's bulk k along z from the network
    API, k_r of the FEM rows, n_cubes 0); a rerun reuses them; --model network drops the DEM
    cube and reuses them again; another gas solves them again."""
    from particlebed.io.packing import read_csv
    from particlebed.network.api import network_conductivity  # not the counted one

    rows, err = _run(tmp_path, capsys, "--model", "both")
    assert len(rows) == 9  # (dem fem, dem network, sc fem) x (20 Torr, 760 Torr, vacuum)
    assert stubbed == [("fem", "dem"), ("network", 2), ("fem", "sc")]
    assert "dem network: the whole bed (441 spheres), 2 conditions" in err
    out = tmp_path / "out"
    net, fem = rows[("dem", "network", 101325.0)], rows[("dem", "fem", 101325.0)]
    (packing,) = out.glob("packing_*/packing.csv")
    direct = network_conductivity(read_csv(packing), "silica", "N2", 300.15, 101325.0)
    assert float(net["k_sg_W_mK"]) == pytest.approx(direct.cases[0].k_sg_bulk_W_mK, rel=1e-9)
    assert float(net["k_s_W_mK"]) == pytest.approx(direct.cases[0].k_s_bulk_W_mK, rel=1e-9)
    k_sg, k_s, k_g = (float(net[k]) for k in ("k_sg_W_mK", "k_s_W_mK", "k_g_W_mK"))
    assert k_sg == pytest.approx(k_s + k_g) and k_s > 0 and k_g > 0
    assert net["k_r_W_mK"] == fem["k_r_W_mK"]
    assert float(net["k_eff_W_mK"]) == pytest.approx(k_sg + float(net["k_r_W_mK"]))
    assert int(net["n_cubes"]) == 0 and net["contacts"] == "network" and fem["n_cubes"] == "1"
    assert net["packing_density"] == fem["packing_density"]
    vacuum = rows[("dem", "network", 1.33)]
    assert float(vacuum["k_sg_W_mK"]) == pytest.approx(k_s) and float(vacuum["k_g_W_mK"]) == 0
    assert float(rows[("dem", "network", 2666.45)]["k_g_W_mK"]) < k_g
    report = (out / "report.md").read_text()
    assert "| dem | network | 330 |" in report and "model both" in report
    assert {r["model"] for r in json.loads((out / "results.json").read_text())} == {
        "fem",
        "network",
    }
    stored = sorted(out.glob("cases/network_dem_330um_s*_300.15K_*Pa.json"))
    assert len(stored) == 2
    n2 = json.loads(stored[-1].read_text())
    assert n2["inputs"]["study"]["gas"] == "N2" and n2["inputs"]["options"]["directions"] == "z"
    written = [p.stat().st_mtime_ns for p in stored]

    del stubbed[:]
    rows2, err = _run(tmp_path, capsys, "--model", "both")
    assert stubbed == [] and "dem network: reused 2 of 2 conditions" in err  # nothing solved
    assert rows2[("dem", "network", 101325.0)] == net
    rows3, err = _run(tmp_path, capsys, "--model", "network")
    assert stubbed == [] and ("dem", "fem", 101325.0) not in rows3  # no DEM cube at all
    assert rows3[("dem", "network", 101325.0)] == net and ("sc", "fem", 101325.0) in rows3
    assert [p.stat().st_mtime_ns for p in stored] == written

    rows4, err = _run(tmp_path, capsys, "--model", "network", config=TINY_STUDY.replace("N2", "He"))
    assert stubbed == [("network", 2), ("fem", "sc")]
    assert 'dem network: 2 stored conditions had other inputs, solved again (study.gas: "N2"' in err
    he = rows4[("dem", "network", 101325.0)]
    assert float(he["k_g_W_mK"]) > 2 * k_g and he["k_s_W_mK"] == net["k_s_W_mK"]
    assert json.loads(stored[-1].read_text())["key"] != n2["key"]


def test_cubes_apply_to_the_fem_rows_only(stubbed, tmp_path, capsys):
    """--model both --cubes 2: the FEM rows average two cubes, the network rows are the whole
    bed once; --model network with cubes is refused before any work."""
    rows, _ = _run(tmp_path, capsys, "--model", "both", "--cubes", "2")
    assert int(rows[("dem", "fem", 101325.0)]["n_cubes"]) == 2
    assert int(rows[("dem", "network", 101325.0)]["n_cubes"]) == 0
    assert [k for k in stubbed if k[0] == "network"] == [("network", 2)]
    from particlebed.study import StudyConfig

    with pytest.raises(ParameterError, match="cubes: invalid value 2; allowed: 1 with model"):
        StudyConfig(model="network", cubes=2)
    with pytest.raises(ParameterError, match="model"):
        StudyConfig(model="bem")


def test_reproduce_passes_the_model_to_the_dem_beds(tmp_path):
    from particlebed import reproduce as rp

    study, _ = rp.task_configs(rp.ReproduceTask(23e-6, False, True, "x", model="both"))
    assert study.model == "both" and study.network_bed
    assert study.fem_structures == ("dem", "sc")
    study, _ = rp.task_configs(rp.ReproduceTask(23e-6, False, True, "x", model="network"))
    assert study.fem_structures == ("sc",)
    default, _ = rp.task_configs(rp.ReproduceTask(23e-6, False, True, "x"))
    assert default.model == "fem" and not default.network_bed
    with pytest.raises(ParameterError, match="model"):
        rp.reproduce(tmp_path, model="nework", workers=1)
    with pytest.raises(ParameterError, match="cubes"):
        rp.reproduce(tmp_path, model="network", cubes=2, workers=1)

    def task(t):
        rows = [{"structure": t.structure, "model": "fem", "diameter_m": t.diameter_m}]
        if t.structure == "dem":
            rows.append({**rows[0], "model": "network"})
        return [{**r, "temperature_K": 300.0, "pressure_Pa": 1e5} for r in rows], {}, {}

    with rp.use_stages(rp.ReproduceStages(run=task)):
        res = rp.reproduce(tmp_path, quick=True, workers=1, progress=False, model="both")
    assert [(r["structure"], r["model"]) for r in res.rows[:3]] == [
        ("dem", "fem"),
        ("dem", "network"),
        ("dem", "fem"),
    ]
    assert any("model both" in n for n in res.notes)


def test_figures_show_fem_and_network_side_by_side():
    """Fig. 4: a line per (structure, model), the network's in its own style with open
    markers, named in the legend; Fig. 6: the network's bars hatched, beside the FEM's."""
    import particlebed.visuals.study as fig

    kept = []
    rows = []
    for s, m in (("dem", "fem"), ("dem", "network"), ("sc", "fem")):
        for tc in (27, 700):
            for p in (2666.4, 101325.0):
                rows.append(
                    {
                        "structure": s,
                        "model": m,
                        "diameter_m": D,
                        "temperature_K": tc + 273.15,
                        "pressure_Pa": p,
                        "k_eff_W_mK": 0.2 + (0.01 if m == "network" else 0.0),
                        "k_s_W_mK": 0.01,
                        "k_g_W_mK": 0.18,
                        "k_r_W_mK": 0.01,
                        "k_zbs_W_mK": 0.15,
                    }
                )
    kept.append(fig.plot_k_vs_temperature(rows, None))  # the returned Figure
    ax = kept[-1].axes[0]
    net = [ln for ln in ax.lines if ln.get_markerfacecolor() == "white"]  # open markers
    assert len(net) == 2 and all(ln.get_marker() == "o" for ln in net)  # dem, per pressure
    fem = [ln for ln in ax.lines if ln.get_marker() == "o" and ln not in net]
    assert len(fem) == 2 and fem[0].get_linestyle() == "-"
    assert tuple(net[0]._unscaled_dash_pattern[1]) == fig.NETWORK_STYLE[1]  # dash-dot-dot
    legend = [t.get_text() for t in kept[-1].legends[0].get_texts()]
    assert "DEM bed (FEM)" in legend and "DEM bed (network)" in legend
    zbs = [ln for ln in ax.lines if ln.get_linestyle() == ":"]
    assert len(zbs) == 2  # once per pressure, not once per model
    kept.append(fig.plot_k_vs_pressure(rows, None))  # the returned Figure
    assert "DEM bed (network)" in [t.get_text() for t in kept[-1].legends[0].get_texts()]
    kept.append(fig.plot_contributions(rows, None))  # the returned Figure
    ax = kept[-1].axes[0]
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert labels[:2] == ["dem 27 C", "dem net 27 C"]
    hatched = [p for p in ax.patches if p.get_hatch()]
    assert len(hatched) == 3 * 2  # three segments of the two network bars
    assert "network" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_a_case_edited_by_hand_is_solved_again(stubbed, tmp_path, capsys):
    """A stored case whose numbers were changed after it was written (its checksum no longer
    matches) is not reused: it is solved again and the run says so; the others are reused."""
    import json

    rows, _ = _run(tmp_path, capsys, "--model", "both")
    path = sorted((tmp_path / "out" / "cases").glob("sc_*101325.0Pa.json"))[0]
    case = json.loads(path.read_text())
    assert len(case["checksum"]) == 64
    case["k_sg_W_mK"] *= 2.0
    path.write_text(json.dumps(case))
    del stubbed[:]
    again, err = _run(tmp_path, capsys, "--model", "both")
    assert "sc: 1 stored conditions did not match their checksum" in err, err
    assert stubbed == [("fem", "sc")]  # that cell only: the DEM cube and the network reused
    assert again == rows


def test_a_pour_of_another_seed_left_in_the_folder_gets_no_figure(stubbed, tmp_path, capsys):
    """A rerun with another seed into the same folder: the report and run.json list the
    profile figure of this run's pour only, not the earlier seed's, whose pour stays."""
    import json

    _run(tmp_path, capsys)
    other = TINY_STUDY.replace("[dem]\n", "[dem]\nseed = 7\n")
    _run(tmp_path, capsys, config=other)
    out = tmp_path / "out"
    assert len(list(out.glob("packing_*"))) == 2  # both pours are still there
    listed = json.loads((out / "run.json").read_text())["files"]
    profiles = [f for f in listed if f.startswith("fig2_profiles_")]
    assert profiles == ["fig2_profiles_packing_330um_s7.png"], profiles
    report = (out / "report.md").read_text()
    assert "packing_330um_s7" in report and "s32452843" not in report


def test_a_bed_too_small_for_the_networks_bulk_is_refused_before_the_pour(tmp_path, capsys):
    """model network on a bed that cannot have a bulk region 2 D inside it: one line from the
    config, before any pour (it was refused after pouring)."""
    from particlebed.study import StudyServices, use_services

    def no_pour(*args, **kwargs):
        raise AssertionError("poured before the bed was checked")

    small = TINY_STUDY.replace("n_particles = 441", "n_particles = 60")
    with use_services(StudyServices(pour=no_pour)):
        cfg = tmp_path / "bed.toml"
        cfg.write_text(small)
        assert main(["run", str(cfg), "--out", str(tmp_path / "o"), "--model", "network"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "n_particles" in err[0] and "model network" in err[0], err
