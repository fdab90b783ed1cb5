"""Results as tables for notebooks: ``to_dataframe()`` and short ``repr`` lines.

The result dataclasses of conduction, network and study (``ConductivityResult``,
``CubesResult``, ``NetworkResult``, ``StudyResult``) hold their rows as plain dicts or
dataclasses; :func:`to_dataframe` turns such rows into a pandas DataFrame (pandas is optional:
``pip install particlebed[notebook]``), with the units in the column names as everywhere.
"""

from collections.abc import Iterable
from dataclasses import asdict, is_dataclass
from typing import Any

from particlebed.errors import ParameterError


def to_dataframe(rows: Iterable[Any], **constant: Any):
    """A pandas DataFrame of ``rows`` (dicts or dataclasses, one row each; nested profiles
    and other non-scalar fields left out), with the ``constant`` columns first."""
    try:
        import pandas as pd
    except ImportError:  # an optional dependency
        raise ParameterError(
            "to_dataframe", "pandas missing", "pandas installed (pip install pandas)"
        ) from None
    table = []
    for row in rows:
        d = asdict(row) if is_dataclass(row) else dict(row)
        scalars = {k: v for k, v in d.items() if v is None or isinstance(v, int | float | str)}
        table.append({**constant, **scalars})
    return pd.DataFrame(table)


def span(values: Iterable[float], unit: str = "W/m K") -> str:
    """``"0.11 .. 0.18 W/m K"`` (or one value) for a repr line."""
    v = [float(x) for x in values]
    if not v:
        return "none"
    lo, hi = min(v), max(v)
    return f"{lo:.4g} {unit}" if lo == hi else f"{lo:.4g} .. {hi:.4g} {unit}"
