"""Local pore size of the gas phase, for the Knudsen gas model (``physics.rarefaction``).

l(x) = d_1(x) + d_2(x): the sum of the distances from x to the two nearest sphere surfaces,
i.e. the width of the gas layer through x. It is exact for a parallel gap (l = delta at every
point of it), gives the local gap width h(r) in the thin film between two nearly touching
spheres (to leading order in h / R, where a voxel image could not resolve it) and about the
inscribed diameter in the middle of an open pore. It is computed from every sphere near the
point, also those outside the conduction cube (``CubeGeometry.pore_spheres``), so the cube's
faces do not shrink the pores they cut.
"""

import numpy as np
from scipy.spatial import cKDTree


def local_pore_size(
    points_D: np.ndarray, centres_D: np.ndarray, radii_D: np.ndarray, neighbours: int = 4
) -> np.ndarray:
    """l(x) = d_1 + d_2 for each of ``points_D`` (n x 3), in the units of the inputs (D).

    The two nearest surfaces are looked for among the ``neighbours`` nearest centres, and the
    search is widened (4x the centres) for every point where a sphere beyond them could still
    be nearer: its surface is at least (distance to the last centre searched) - (largest
    radius) away. So the result is exact for any mix of sizes; for equal spheres the nearest
    surfaces are those of the nearest centres and the first search settles every point.
    Points inside a sphere (d < 0, only round-off at the interface) count as on its surface.
    """
    pts = np.atleast_2d(np.asarray(points_D, float))
    c = np.asarray(centres_D, float)
    r = np.asarray(radii_D, float)
    if len(r) < 2:
        raise ValueError("the pore size needs at least two spheres")
    tree = cKDTree(c)
    out = np.empty(len(pts))
    todo = np.arange(len(pts))
    k = min(max(neighbours, 2), len(r))
    while todo.size:
        dist, idx = tree.query(pts[todo], k=k, workers=-1)  # every core; exact either way
        surf = np.maximum(dist - r[idx], 0.0)
        two = np.partition(surf, 1, axis=1)[:, :2]
        out[todo] = two.sum(axis=1)
        if k == len(r):
            break
        unsure = two[:, 1] > dist[:, -1] - r.max()
        todo = todo[unsure]
        k = min(4 * k, len(r))
    return out


def element_pore_size(
    points_D: np.ndarray,
    tets: np.ndarray,
    elements: np.ndarray,
    centres_D: np.ndarray,
    radii_D: np.ndarray,
) -> np.ndarray:
    """Pore size at the centroids of the tetrahedra ``elements`` (indices into ``tets``, 4 x m;
    ``points_D`` 3 x n), in D."""
    centroid = points_D[:, tets[:, elements]].mean(axis=1).T
    return local_pore_size(centroid, centres_D, radii_D)
