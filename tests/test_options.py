"""The options objects and their schema: one declarative schema (particlebed.schema) checks
a value the same way from Python, TOML and the CLI, and exports the config file's JSON Schema."""

import json
import tomllib
from pathlib import Path

import pytest

from particlebed.cli.main import main
from particlebed.conduction import ConditionGrid, CubeOptions
from particlebed.errors import ParameterError
from particlebed.network.options import NetworkOptions

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_a_condition_grid_takes_units_single_values_and_pairs():
    g = ConditionGrid(temperatures_K="27C,700C", pressures_Pa=["20torr", "1atm"], gas="He")
    assert g.temperatures_K == (300.15, 973.15)
    assert g.pressures_Pa == pytest.approx((20 * 101325 / 760, 101325.0))
    assert len(g.conditions) == 4 and g.conditions[0] == (300.15, g.pressures_Pa[0])
    assert ConditionGrid(300.0, 1e5).conditions == [(300.0, 1e5)]
    assert ConditionGrid(points=[("27C", "760torr")]).conditions == [(300.15, 101325.0)]
    assert g.only([(300.15, 101325.0)]).conditions == [(300.15, 101325.0)]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"temperatures_K": (300.0, 300.0)}, "temperatures_K.*each value once"),
        ({"pressures_Pa": "-5torr"}, "pressures_Pa"),
        ({"temperatures_K": 5000.0}, "temperatures_K.*2000"),
        ({"points": [(300.0,)]}, "points.*pairs"),
    ],
)
def test_a_bad_grid_is_one_line_naming_the_field(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        ConditionGrid(**kwargs)


def test_cube_options_check_every_field_once():
    o = CubeOptions(edge_D="5", cubes="3", neck="0.1", contacts="resolved", resolution="quick")
    assert (o.edge_D, o.cubes, o.neck) == (5.0, 3, 0.1)
    assert o.mesh_resolution().contacts == "resolved"
    assert o.gas().name == "knudsen"
    for kwargs, message in [
        ({"edge_D": 0.5}, "edge_D"),
        ({"cubes": 0}, "cubes"),
        ({"cubes": True}, "cubes"),
        ({"neck": 1.5}, "neck"),
        ({"contacts": "bridges"}, "contacts"),
        ({"gas_model": "slip"}, "gas_model"),
        ({"vacuum": "on"}, "vacuum"),
        ({"k_g_W_mK": 1.0}, "ks/kg"),
        ({"cubes": 2, "centre_m": (0.0, 0.0, 0.0)}, "centre"),
        ({"rtol": 1.0}, "rtol"),
        ({"solver": "gauss"}, "solver"),
    ]:
        with pytest.raises(ParameterError, match=message):
            CubeOptions(**kwargs)


def test_network_options_check_every_field_once():
    o = NetworkOptions(directions="x,z", cutoff="0.5", max_gap_D="0.3")
    assert o.directions == ("x", "z") and o.cutoff == 0.5 and o.max_gap_D == 0.3
    for kwargs, message in [
        ({"directions": "xx"}, "direction"),
        ({"directions": "w"}, "direction"),
        ({"cutoff": 2.0}, "cutoff"),
        ({"max_gap_D": 0.0}, "max_gap"),
        ({"boundary": "plates"}, "boundary"),
        ({"solver": "gauss"}, "solver"),
        ({"gas_model": "slip"}, "gas_model"),
    ]:
        with pytest.raises(ParameterError, match=message):
            NetworkOptions(**kwargs)


def test_the_config_json_schema_has_every_key_of_every_section(capsys):
    from particlebed.config import SECTION_KEYS

    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    sections = schema["properties"]
    assert set(sections) == set(SECTION_KEYS)
    for name, keys in SECTION_KEYS.items():
        assert set(sections[name]["properties"]) == set(keys), name
    assert sections["conditions"]["properties"]["pressures_Pa"]["x-unit"] == "Pa"
    # the shipped examples use only keys the schema knows
    for path in EXAMPLES.glob("*.toml"):
        for section, table in tomllib.loads(path.read_text()).items():
            assert set(table) <= set(sections[section]["properties"]), (path.name, section)
