"""Temperature and heat-flux fields of a conduction solve as VTU (ParaView), via meshio."""

from pathlib import Path

import numpy as np

from particlebed.io.atomic import atomic_path

#: elements whose heat flux is computed at a time (memory: about 1 kB each)
_CHUNK = 250_000


def write_temperature_vtu(
    path: str | Path,
    points_D: np.ndarray,
    tets: np.ndarray,
    temperature: np.ndarray,
    conductivity_W_mK: np.ndarray,
    solid: np.ndarray,
    diameter_m: float,
    temperature_offset_K: float = 0.0,
) -> Path:
    """Write a tetrahedral mesh (coordinates in m) with point data ``temperature_K`` and cell
    data ``heat_flux_W_m2`` (q = -k grad T, per P1 element), ``conductivity_W_mK``, ``solid``.

    ``points_D`` may contain duplicated interface nodes (the gas side of Kapitza jumps), so the
    temperature jump is visible."""
    import meshio

    x = points_D.T * diameter_m
    flux = np.empty((tets.shape[1], 3))
    for lo in range(0, tets.shape[1], _CHUNK):  # in chunks: (m, 3, 3) arrays of a whole
        t = tets[:, lo : lo + _CHUNK]  # 4 D cube took GBs
        a, b, c, d = (x[t[k]] for k in range(4))
        # gradient of the P1 interpolant: solve J^T grad = dT for each element
        J = np.stack([b - a, c - a, d - a], axis=1)  # (m, 3, 3) rows are edge vectors
        dT = np.stack([temperature[t[k]] - temperature[t[0]] for k in (1, 2, 3)], axis=1)
        grad = np.linalg.solve(J, dT[..., None])[..., 0]
        flux[lo : lo + _CHUNK] = -conductivity_W_mK[lo : lo + _CHUNK, None] * grad
    mesh = meshio.Mesh(
        x,
        [("tetra", tets.T.astype(np.int64))],
        point_data={"temperature_K": temperature + temperature_offset_K},
        cell_data={
            "heat_flux_W_m2": [flux],
            "conductivity_W_mK": [conductivity_W_mK],
            "solid": [solid.astype(np.int32)],
        },
    )
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    return Path(path)
