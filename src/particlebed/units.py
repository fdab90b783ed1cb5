"""Parsing of quantities with units ("760torr", "25C", "330um") into SI floats."""

import re

from particlebed.errors import ParameterError

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s].*?)?\s*$")

#: Factors to pascal.
PRESSURE_UNITS = {
    "pa": 1.0,
    "hpa": 1e2,
    "kpa": 1e3,
    "mpa": 1e6,
    "bar": 1e5,
    "mbar": 1e2,
    "atm": 101325.0,
    "torr": 101325.0 / 760.0,
    "mtorr": 101325.0 / 760.0e3,
    "mmhg": 133.322387415,
    "psi": 6894.757293168,
}

#: Factors to metre.
LENGTH_UNITS = {
    "m": 1.0,
    "cm": 1e-2,
    "mm": 1e-3,
    "um": 1e-6,
    "µm": 1e-6,
    "micron": 1e-6,
    "nm": 1e-9,
}

#: Factors to second.
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "min": 60.0, "h": 3600.0}


def _split(text: str, parameter: str) -> tuple[float, str]:
    m = _NUMBER.match(str(text))
    if not m:
        raise ParameterError(parameter, text, "a number with an optional unit, e.g. 760torr")
    return float(m.group(1)), (m.group(2) or "").strip()


def _scaled(text: str | float, parameter: str, units: dict[str, float], default: str) -> float:
    if isinstance(text, int | float):
        return float(text)
    value, unit = _split(text, parameter)
    if not unit:
        return value * units[default]
    factor = units.get(unit.lower()) if unit not in units else units[unit]
    if factor is None:
        raise ParameterError(parameter, text, f"units {', '.join(sorted(set(units)))}")
    return value * factor


def parse_pressure(text: str | float, parameter: str = "pressure") -> float:
    """Pressure in Pa from e.g. ``"760torr"``, ``"20 Torr"``, ``"101325Pa"``, ``"1atm"``.

    A bare number is taken as Pa.
    """
    return _scaled(text, parameter, PRESSURE_UNITS, "pa")


def parse_temperature(text: str | float, parameter: str = "temperature") -> float:
    """Temperature in K from e.g. ``"298K"``, ``"25C"``, ``"25degC"``. A bare number is K."""
    if isinstance(text, int | float):
        return float(text)
    value, unit = _split(text, parameter)
    u = unit.lower().replace("°", "").replace("deg", "")
    if u in ("", "k"):
        return value
    if u == "c":
        return value + 273.15
    if u == "f":
        return (value - 32.0) * 5.0 / 9.0 + 273.15
    raise ParameterError(parameter, text, "units K, C, degC, F")


def parse_length(text: str | float, parameter: str = "length") -> float:
    """Length in m from e.g. ``"330um"``, ``"0.33mm"``, ``"330e-6"`` (bare number: m)."""
    return _scaled(text, parameter, LENGTH_UNITS, "m")


def parse_time(text: str | float, parameter: str = "time") -> float:
    """Time in s from e.g. ``"10ms"`` (bare number: s)."""
    return _scaled(text, parameter, TIME_UNITS, "s")


def parse_number(text: str | float, parameter: str) -> float:
    """A plain dimensionless number, with a clear error if it is not one."""
    if isinstance(text, int | float):
        return float(text)
    value, unit = _split(text, parameter)
    if unit:
        raise ParameterError(parameter, text, "a plain number without unit")
    return value
