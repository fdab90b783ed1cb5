"""Transient hot-wire method: data reduction (k from dT against ln t) and a forward model."""

from particlebed.hotwire.reduce import HotWireResult, reduce_hot_wire
from particlebed.hotwire.simulate import HotWireSimulation, finite_wire_rise, line_source_rise

__all__ = [
    "HotWireResult",
    "HotWireSimulation",
    "finite_wire_rise",
    "line_source_rise",
    "reduce_hot_wire",
]
