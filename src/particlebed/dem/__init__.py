"""Discrete element packing: cohesive Hertz spheres poured into a box.

The contact law is a plug-in chosen by name (``PackingConfig.contact_law``, a key of
:data:`CONTACT_LAWS`: ``hertz_sjkr``, the default, ``hertz``, ``linear``; ``dem/contact.py``).
Two engines behind one signature, ``engine(config, material=None, work_dir=None,
progress=None) -> PourResult`` (a :class:`~particlebed.structure.packing.Packing` and the run's
metadata): ``"numba"`` (our kernels, :func:`pour_numba`) and ``"liggghts"`` (LIGGGHTS 3.8 run
with mpirun, :func:`pour_liggghts`). Neither analyses nor writes its packing;
``particlebed.packing.make_packing`` does that for either.
"""

from collections.abc import Callable

from particlebed.dem.config import PackingConfig
from particlebed.dem.contact import CONTACT_LAWS, get_contact_law
from particlebed.dem.engine import PourSimulation, pour, pour_numba
from particlebed.dem.liggghts import pour_liggghts
from particlebed.dem.result import PourResult
from particlebed.errors import ParameterError
from particlebed.structure.packing import Packing

#: The DEM engines by name, all with the signature of :func:`pour_numba`.
ENGINES: dict[str, Callable[..., PourResult]] = {"numba": pour_numba, "liggghts": pour_liggghts}


def get_engine(name: str) -> Callable[..., PourResult]:
    """The engine adapter called ``name`` (a key of :data:`ENGINES`)."""
    if name not in ENGINES:
        raise ParameterError("engine", name, " or ".join(ENGINES))
    return ENGINES[name]


__all__ = [
    "CONTACT_LAWS",
    "ENGINES",
    "Packing",
    "PackingConfig",
    "PourResult",
    "PourSimulation",
    "get_contact_law",
    "get_engine",
    "pour",
    "pour_liggghts",
    "pour_numba",
]
