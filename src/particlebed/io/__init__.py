"""File formats: CSV, LIGGGHTS/LAMMPS dumps, VTK, JSON. Nothing else in the package writes files."""
