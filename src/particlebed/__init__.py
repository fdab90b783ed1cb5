"""particlebed: effective thermal conductivity of particle beds from their packing structure.

Layers, imported in one direction only::

    physics/     property and closed-form models (gas, solid, contact, radiation, bed models)
    structure/   lattices and packing analysis
    dem/         discrete element packing engine
    conduction/  finite-element conduction through a cube of the bed
    hotwire/     transient hot-wire data reduction and forward model
    io/          file formats (CSV, LIGGGHTS dumps, VTK, JSON)
    cli/         argument parsing; calls the public functions above

All quantities are SI inside the package; field names carry their unit.
"""

from particlebed.errors import ParameterError

__version__ = "0.1.0"

__all__ = ["ParameterError", "__version__"]
