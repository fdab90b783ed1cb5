"""Packing structure: lattices and analysis of packings (density profiles, contacts, RDF)."""

from particlebed.structure.analysis import StructureReport, analyze_packing
from particlebed.structure.lattice import lattice_packing

__all__ = ["StructureReport", "analyze_packing", "lattice_packing"]
